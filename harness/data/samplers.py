"""Goal relabelling (the standard HIQL / OGBench scheme), as pure index arithmetic in JAX.

Every function works on a dict of device arrays (`device_tables`) and a PRNG key, so batches are
drawn inside `jax.jit` / `lax.scan` and training never returns to the host between updates.
`numpy_batch` gives non-JAX plugins the same batches as numpy arrays.

Conventions (OGBench): a goal is an observation of the dataset, identified by its index; the
transition at index t "reaches" goal index g when t == g, giving reward 0 and mask 0, otherwise
reward -1 and mask 1 (HIQL's negative sparse reward).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from harness.data.dataset import GoalDataset

Tables = dict[str, jax.Array]


@dataclass(frozen=True)
class GoalSampling:
    """Probabilities and offsets of the goal relabelling; defaults are HIQL's."""

    value_p_curgoal: float = 0.2
    value_p_trajgoal: float = 0.5
    value_p_randomgoal: float = 0.3
    value_geom_sample: bool = True
    actor_p_trajgoal: float = 1.0
    actor_p_randomgoal: float = 0.0
    actor_geom_sample: bool = False
    high_p_randomgoal: float = 0.3  # HIQL's high-level random-goal probability
    discount: float = 0.99
    waysteps: int = 25  # H: subgoals are s_{min(t+H, end)}
    negative_reward: bool = True  # rewards in {-1, 0} (HIQL) instead of {0, 1}


def device_tables(dataset: GoalDataset, extras: dict[str, np.ndarray] | None = None) -> Tables:
    """The dataset as device arrays, plus per-transition episode-end indices for relabelling."""
    tables = {
        "observations": dataset.observations,
        "next_observations": dataset.next_observations,
        "actions": dataset.actions,
        "end_index": dataset.end_index,
    }
    tables.update(extras or {})
    return {k: jnp.asarray(v) for k, v in tables.items()}


def dataset_size(tables: Tables) -> int:
    return int(tables["observations"].shape[0])


def future_geometric(key: jax.Array, idx: jax.Array, end: jax.Array, discount: float) -> jax.Array:
    """t + k with k ~ Geometric(p = 1 - gamma) (k >= 1), clipped to the trajectory end."""
    u = jax.random.uniform(key, idx.shape, minval=1e-7, maxval=1.0)
    k = jnp.floor(jnp.log(u) / jnp.log(discount)).astype(jnp.int32) + 1
    return jnp.minimum(idx + k, end)


def future_uniform(key: jax.Array, idx: jax.Array, end: jax.Array) -> jax.Array:
    """A uniform index in [min(t + 1, end), end] of the same trajectory (OGBench's rounding)."""
    d = jax.random.uniform(key, idx.shape)
    return jnp.round(jnp.minimum(idx + 1, end) * d + end * (1.0 - d)).astype(jnp.int32)


def mixed_goals(
    key: jax.Array,
    idx: jax.Array,
    tables: Tables,
    p_cur: float,
    p_traj: float,
    p_random: float,
    geom: bool,
    discount: float,
) -> jax.Array:
    """Goal indices: current state w.p. p_cur, a future state of the same trajectory w.p. p_traj
    (geometric or uniform offset), a random dataset state w.p. p_random."""
    k_traj, k_rand, k_pick = jax.random.split(key, 3)
    end = tables["end_index"][idx]
    traj = future_geometric(k_traj, idx, end, discount) if geom else future_uniform(k_traj, idx, end)
    rand = jax.random.randint(k_rand, idx.shape, 0, dataset_size(tables))
    u = jax.random.uniform(k_pick, idx.shape)
    total = p_cur + p_traj + p_random
    goal = jnp.where(u < p_traj / total, traj, rand)  # traj or random ...
    return jnp.where(u >= (p_traj + p_random) / total, idx, goal)  # ... or the current state


def goal_rewards(idx: jax.Array, goal_idx: jax.Array, negative: bool) -> tuple[jax.Array, jax.Array]:
    """(rewards, masks) of reaching goal index `goal_idx` at transition `idx`."""
    success = (idx == goal_idx).astype(jnp.float32)
    return success - (1.0 if negative else 0.0), 1.0 - success


def sample_indices(key: jax.Array, tables: Tables, batch_size: int) -> jax.Array:
    return jax.random.randint(key, (batch_size,), 0, dataset_size(tables))


def value_batch(key: jax.Array, idx: jax.Array, tables: Tables, cfg: GoalSampling) -> dict[str, jax.Array]:
    """s, a, s', value goals, rewards, masks (GC-IQL / HIQL value learning, Eq. 11)."""
    goal_idx = mixed_goals(
        key,
        idx,
        tables,
        cfg.value_p_curgoal,
        cfg.value_p_trajgoal,
        cfg.value_p_randomgoal,
        cfg.value_geom_sample,
        cfg.discount,
    )
    rewards, masks = goal_rewards(idx, goal_idx, cfg.negative_reward)
    return {
        "observations": tables["observations"][idx],
        "next_observations": tables["next_observations"][idx],
        "actions": tables["actions"][idx],
        "value_goals": tables["observations"][goal_idx],
        "rewards": rewards,
        "masks": masks,
    }


def actor_goals(key: jax.Array, idx: jax.Array, tables: Tables, cfg: GoalSampling) -> jax.Array:
    """Flat actor goals (GCBC / GC-IQL): by default a uniform future state of the same trajectory."""
    p_traj, p_rand = cfg.actor_p_trajgoal, cfg.actor_p_randomgoal
    goal_idx = mixed_goals(key, idx, tables, 1.0 - p_traj - p_rand, p_traj, p_rand, cfg.actor_geom_sample, cfg.discount)
    return tables["observations"][goal_idx]


def hierarchical_targets(key: jax.Array, idx: jax.Array, tables: Tables, cfg: GoalSampling) -> dict[str, jax.Array]:
    """HIQL's targets: low-level goal s_{min(t+H, end)}; high-level goal g (uniform future w.p.
    1 - high_p_randomgoal, else a random state) and its subgoal target s_{min(t+H, g or end)}."""
    k_goal, k_rand, k_pick = jax.random.split(key, 3)
    end = tables["end_index"][idx]
    low_goal = jnp.minimum(idx + cfg.waysteps, end)
    traj_goal = (
        future_geometric(k_goal, idx, end, cfg.discount) if cfg.actor_geom_sample else future_uniform(k_goal, idx, end)
    )
    rand_goal = jax.random.randint(k_rand, idx.shape, 0, dataset_size(tables))
    pick_random = jax.random.uniform(k_pick, idx.shape) < cfg.high_p_randomgoal
    high_goal = jnp.where(pick_random, rand_goal, traj_goal)
    high_target = jnp.where(pick_random, low_goal, jnp.minimum(idx + cfg.waysteps, traj_goal))
    obs = tables["observations"]
    return {
        "low_actor_goals": obs[low_goal],
        "high_actor_goals": obs[high_goal],
        "high_actor_targets": obs[high_target],
        "high_actor_goal_index": high_goal,
        "high_actor_random": pick_random,
    }


def hierarchical_batch(key: jax.Array, tables: Tables, batch_size: int, cfg: GoalSampling) -> dict[str, Any]:
    """Everything a hierarchical (HIQL-style) update reads, from one set of sampled transitions."""
    k_idx, k_value, k_actor, k_high = jax.random.split(key, 4)
    idx = sample_indices(k_idx, tables, batch_size)
    return {
        **value_batch(k_value, idx, tables, cfg),
        "actor_goals": actor_goals(k_actor, idx, tables, cfg),
        **hierarchical_targets(k_high, idx, tables, cfg),
        "indices": idx,
    }


def numpy_batch(batch: dict[str, jax.Array]) -> dict[str, np.ndarray]:
    """Host copies of a batch, for plugins that are not written in JAX."""
    return {k: np.asarray(v) for k, v in batch.items()}
