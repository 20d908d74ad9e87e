"""TE, target evaluation (Eq. 8-9): a twin goal value TE(s, g) updated only between consecutive region
entries s_{t1} in z_i -> s_{t2} in z_{i+1}, where s_{t2} is any trajectory's entry state of z_{i+1}
(cross-trajectory backup; own trajectory only in RD-HRL-CU), discount gamma^d and the reward of reaching g on
[t1, t2'] (Eq. 9); and the steps to a goal that V (or TE) implies, which acting reads.

Choices where the paper is silent:
  * TE start states s_{t1} (`te_starts`): "entries" = region ENTRY steps that have a next entry on their own
    trajectory (uniform over them; the paper's skeleton pairs z_i -> z_{i+1}); "every-state" = every step with
    a next entry on its own trajectory, its macro-step ending at that entry (d = the steps to it, Eq. 9's
    reward over them), so TE is trained wherever TI's A^TI, RD-HRL-TRE and RD-HRL-TI read it (App. G.3 says
    TE is "not for any states in the dataset", Eq. 10 reads TE(s_t, g) at any s_t: the paper is two-sided).
    Either way s_{t2} is a uniform entry state of z_{i+1} = c_{s_{t2'}} from any trajectory.
  * TE goals: HIQL's value-goal mixture relative to t1 (current / geometric future / random).
  * TE rewards (`te_reward`): "negative" (default) is HIQL's -1 per step summed over the macro-step,
    r = -(1 - gamma^k) / (1 - gamma) with k = steps until g is reached on [t1, t2'] (then the backup stops)
    or k = d, so TE lives on V's scale; "paper" is Eq. 9 literally, r in {0, 1}, which puts TE in [0, 1] and
    makes A^TI tiny, so exp(beta^d A^TI) ~ 1. Eq. 8 writes an L2 norm; we use HIQL's machinery instead (its
    value_loss on TE's network and batch): IQL expectile loss (`te_expectile`) on the twin TE, the min of the
    twin target TE for the target and a Polyak target network (tau as HIQL).
  * Steps to a goal (direct_goal_steps, ti_reached_steps): V = -(1 - gamma^k) / (1 - gamma) gives
    k = log(1 + (1 - gamma) V) / log(gamma); without V (RD-HGCBC) TE = gamma^k gives k = log(TE) / log(gamma).
"""

from __future__ import annotations

from functools import cache

import jax
import jax.numpy as jnp

from algorithms import hiql
from algorithms.common.networks import AgentState, GoalValue
from algorithms.rdhrl.config import RDHRLConfig
from harness.data.samplers import Tables, dataset_size, future_uniform, mixed_goals

TE_START_TABLES = {"entries": "te_start_index", "every-state": "te_every_index"}  # te_starts -> its TRE table


@cache
def te_network(cfg: RDHRLConfig) -> GoalValue:
    """TE(s, g): a twin goal value on [s, g] (no goal representation)."""
    return GoalValue(cfg.te_hidden_dims, ensemble=2, layer_norm=cfg.layer_norm, rep_dim=None)


def te_values(cfg: RDHRLConfig, te_params: dict, obs: jax.Array, goals: jax.Array) -> jax.Array:
    """The twin TE's mean TE(s, g)."""
    return hiql.goal_values(te_network(cfg), te_params, obs, goals)


def te_batch(key: jax.Array, tables: Tables, cfg: RDHRLConfig) -> dict[str, jax.Array]:
    """Eq. 8-9: (s_{t1}, s_{t2}, g, r_{t1,t2}, d) for the TE update, all index arithmetic.

    t1: a uniform start (`te_starts`: an entry step, or any step) with a next entry on its own trajectory
    tau; t2' = that next entry
    (tau enters z_{i+1} = c_{s_{t2'}} there, d = t2' - t1); s_{t2}: a uniform entry state of z_{i+1}
    from any trajectory (cross_trajectory) or s_{t2'} itself (RD-HRL-CU). r = 1 iff the goal index
    lies in [t1, t2'] on tau (Eq. 9); the reward is `te_reward`'s (see the module docstring).
    `te_masks` is gamma^(d-1) (1 - reached), so that HIQL's value_loss target
    r + gamma * mask * TE^-(s_{t2}, g) is Eq. 8's r + gamma^d (1 - reached) TE^-(s_{t2}, g).
    """
    k_uniform, k_goal = jax.random.split(key)
    u_start, u_region = jax.random.uniform(k_uniform, (2, cfg.batch_size))
    starts = tables[TE_START_TABLES[cfg.te_starts]]
    n_starts = starts.shape[0]
    t1 = starts[jnp.minimum(jnp.floor(u_start * n_starts).astype(jnp.int32), n_starts - 1)]
    t2_own = tables["next_entry_index"][t1]
    if cfg.cross_trajectory:  # a uniform entry of region c_{s_{t2'}} through the CSR index
        region = tables["labels"][t2_own]
        lo, hi = tables["region_entry_ptr"][region], tables["region_entry_ptr"][region + 1]
        j = jnp.minimum(lo + jnp.floor(u_region * (hi - lo)).astype(jnp.int32), hi - 1)
        t2 = tables["region_entry_idx"][j]
    else:
        t2 = t2_own
    s = cfg.sampling()
    goal = mixed_goals(
        k_goal, t1, tables, s.value_p_curgoal, s.value_p_trajgoal, s.value_p_randomgoal, s.value_geom_sample, s.discount
    )
    d = t2_own - t1
    reached = ((goal >= t1) & (goal <= t2_own)).astype(jnp.float32)
    obs = tables["observations"]
    end = tables["end_index"]
    return {
        "te_observations": obs[t1],
        "te_next_observations": obs[t2],
        "te_goals": obs[goal],
        "te_reached": reached,
        "te_rewards": te_rewards(goal - t1, d, reached, cfg),
        "te_masks": jnp.power(cfg.discount, (d - 1).astype(jnp.float32)) * (1.0 - reached),
        "te_distance": d,
        "te_cross": (end[t2] != end[t1]).astype(jnp.float32),  # s_{t2} on another trajectory than t1
        "te_indices": t1,
        "te_next_entry": t2_own,
        "te_target_index": t2,
        "te_goal_index": goal,
    }


def te_rewards(goal_offset: jax.Array, d: jax.Array, reached: jax.Array, cfg: RDHRLConfig) -> jax.Array:
    """Macro-step reward: Eq. 9's indicator ("paper"), or HIQL's -1 per step summed over the k steps
    until the goal (k = goal - t1 if reached, else d): -(1 - gamma^k) / (1 - gamma) ("negative")."""
    if cfg.te_reward == "paper":
        return reached
    k = jnp.where(reached > 0, goal_offset, d).astype(jnp.float32)
    return -(1.0 - jnp.power(cfg.discount, k)) / (1.0 - cfg.discount)


def te_loss(params: dict, target_params: dict, batch: dict, cfg: RDHRLConfig) -> tuple[jax.Array, dict]:
    """Eq. 8 through HIQL's own value_loss on TE's network and its (s_{t1}, s_{t2}, g, r, gamma^(d-1) mask)
    view of the batch: expectile loss (te_expectile) on the twin TE, min/mean of the target TE."""
    te_view = {
        "observations": batch["te_observations"],
        "next_observations": batch["te_next_observations"],
        "value_goals": batch["te_goals"],
        "rewards": batch["te_rewards"],
        "masks": batch["te_masks"],
    }
    loss, m = hiql.value_loss(te_network(cfg), params, target_params, te_view, cfg.discount, cfg.te_expectile)
    return loss, {
        "te_loss": loss,
        "te_mean": m["v_mean"],
        "te_adv_mean": m["adv_mean"],
        "te_cross_frac": batch["te_cross"].mean(),
        "te_distance": batch["te_distance"].mean(),
    }


# ---------------------------------------------------------------- TE's and V's error against the data


def masked_mean(x: jax.Array, mask: jax.Array) -> jax.Array:
    """The mean of `x` over the rows where `mask` is 1 (0 where there is none)."""
    return (x * mask).sum() / jnp.maximum(mask.sum(), 1.0)


def data_value(steps: jax.Array, discount: float) -> jax.Array:
    """The data's own discounted step count to a goal `steps` ahead on the trajectory, on HIQL's scale (-1 per
    step until the goal): -(1 - gamma^k) / (1 - gamma). An optimal value is at least this (the data's path is
    one path), so an error below 0 is pessimism and above 0 optimism or a shorter path elsewhere."""
    return -(1.0 - jnp.power(discount, steps.astype(jnp.float32))) / (1.0 - discount)


def data_error_batch(key: jax.Array, tables: Tables, cfg: RDHRLConfig) -> dict[str, jax.Array]:
    """Rows to measure TE and V against `data_value`: batch_size / 2 uniform region entry steps and as many
    uniform dataset steps (counted off entries where they are not entry steps), each with a uniform future
    goal of its own trajectory (HIQL's high-level goal rule), so the two sets share one goal distribution."""
    k_entry, k_any, k_goal = jax.random.split(key, 3)
    half = max(cfg.batch_size // 2, 1)
    entries = tables["entry_steps"]
    t_entry = entries[jax.random.randint(k_entry, (half,), 0, entries.shape[0])]
    t_any = jax.random.randint(k_any, (half,), 0, dataset_size(tables))
    t = jnp.concatenate([t_entry, t_any])
    goal = future_uniform(k_goal, t, tables["end_index"][t])
    at_entry = tables["is_entry"][t]
    obs = tables["observations"]
    return {
        "data_observations": obs[t],
        "data_goals": obs[goal],
        "data_values": data_value(goal - t, cfg.discount),
        "data_at_entry": at_entry.astype(jnp.float32),
        "data_off_entry": (~at_entry).astype(jnp.float32),
    }


def te_on_value_scale(te: jax.Array, cfg: RDHRLConfig) -> jax.Array:
    """TE on HIQL's scale: as it is ("negative" reward), or from TE = gamma^k ("paper") -(1 - TE) / (1 - gamma)."""
    return -(1.0 - te) / (1.0 - cfg.discount) if cfg.te_reward == "paper" else te


def data_errors(state: AgentState, batch: dict) -> dict[str, jax.Array]:
    """TE's (and, with a value, V's) mean absolute and mean signed error against the data's own discounted
    step count to g, at region entry states and at the states off entries (`data_error_batch`)."""
    cfg = state.config
    obs, goals, truth = batch["data_observations"], batch["data_goals"], batch["data_values"]
    estimates = {"te": te_on_value_scale(te_values(cfg, state.params["te"], obs, goals), cfg)}
    if cfg.train_value:
        estimates["v"] = hiql.goal_values(hiql.state_networks(state).value, state.params["value"], obs, goals)
    out = {}
    for name, estimate in estimates.items():
        error = estimate - truth
        for where in ("at_entry", "off_entry"):
            mask = batch[f"data_{where}"]
            out[f"{name}_data_error_{where}"] = masked_mean(jnp.abs(error), mask)
            out[f"{name}_data_bias_{where}"] = masked_mean(error, mask)
    return out


# ---------------------------------------------------------------- steps to a goal (acting)


def steps_from_value(v: jax.Array, discount: float) -> jax.Array:
    """k with V = -(1 - gamma^k) / (1 - gamma) (HIQL's -1 per step until the goal)."""
    return jnp.log(jnp.clip(1.0 + (1.0 - discount) * v, 1e-6, 1.0)) / jnp.log(discount)


def steps_from_te(te: jax.Array, discount: float) -> jax.Array:
    """k with TE = gamma^k (Eq. 8-9: reward 1 on reaching g, discount gamma^d per macro-step)."""
    return jnp.log(jnp.clip(te, 1e-6, 1.0)) / jnp.log(discount)


def steps_to_goal(state: AgentState, obs: jax.Array, goal: jax.Array) -> jax.Array:
    """Steps to `goal` implied by V, or by TE where there is no V (RD-HGCBC)."""
    cfg = state.config
    if cfg.train_value:
        value = hiql.state_networks(state).value
        return steps_from_value(hiql.goal_values(value, state.params["value"], obs, goal), cfg.discount)
    te = te_values(cfg, state.params["te"], obs, goal)
    return steps_from_te(te, cfg.discount) if cfg.te_reward == "paper" else steps_from_value(te, cfg.discount)
