"""What tests/test_rdhrl_*.py share: a hand-built toy over 6 clusters (its TRE tables, and the TE pairs and TI
targets it must give), configs by variant name, jitted sampling and acting, and untrained states on toy specs."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from algorithms import hiql, rdhrl
from harness.data.dataset import GoalDataset
from harness.data.samplers import device_tables
from harness.plugin import Spec
from harness.registry import get_algorithm

# Hand-built toy over N = 6 clusters; observation i is [i, 0], so every sampled state names its index.
#   index:   0 1 2 3 4 5 6 | 7 8 9 10 11 | 12 13 14 15
TOY_LABELS = np.array([0, 0, 0, 1, 1, 2, 2, 3, 1, 1, 4, 4, 5, 2, 2, 0])
TOY_ENDS = np.zeros(16, dtype=bool)
TOY_ENDS[[6, 11, 15]] = True
# Within-episode futures: 0:{0,1} 1:{1,2,4} 2:{2,0} 3:{1} 4:{4} 5:{2}; min_future_clusters=2 gives
# Z = {0, 1, 2}. Entries: A 0 (z0), 3 (z1), 5 (z2); B 8 (z1); C 13 (z2), 15 (z0).
TOY_NEXT_ENTRY = [3, 3, 3, 5, 5, 6, 6, 8, 11, 11, 11, 11, 13, 15, 15, 15]
# TE pairs (t1 -> t2'): 0 -> 3 (d 3, z1 entries {3, 8}), 3 -> 5 (d 2, z2 {5, 13}), 13 -> 15 (d 2, z0 {0, 15})
TOY_TE = {0: (3, {3, 8}), 3: (5, {5, 13}), 13: (15, {0, 15})}
EPISODE = np.repeat([0, 1, 2], [7, 5, 4])
# "region-h" targets with H = 2: the first entry >= t + 2 of a region other than the one t last
# entered. A: t=0,1 (in z0) -> 3 (z1); t=2 -> 5; t=3 (last entered z1) -> 5 (z2); t>=4: the next
# entry (8) is on another trajectory, so none. B: entry 8 is < t + 2 for t=7, nothing after: none.
# C: t=12 (no region yet) -> 15; t=13 (in z2) -> 15 (z0); t=14, 15: none. None = the episode end.
TOY_FAR_ENTRY = [3, 3, 5, 5, 6, 6, 6, 11, 11, 11, 11, 11, 15, 15, 15, 15]
TOY_FAR_VALID = [True] * 4 + [False] * 8 + [True, True, False, False]


def toy_tables() -> dict:
    obs = np.stack([np.arange(16, dtype=np.float32), np.zeros(16, np.float32)], axis=1)
    ds = GoalDataset(obs, np.zeros((16, 2), np.float32), obs + 0.5, TOY_ENDS)
    tables, _, _ = rdhrl.tre_tables(TOY_LABELS, TOY_ENDS, 6, 2, waysteps=2)
    return device_tables(ds, tables)


def config(name: str, profile: str = "smoke", **overrides) -> rdhrl.RDHRLConfig:
    return get_algorithm(name).config(profile, overrides)


# jitted once per config (the config is static), then reused: far cheaper than op-by-op execution
sample = jax.jit(rdhrl.sample, static_argnums=2)
act = jax.jit(rdhrl.act)
act_towards = jax.jit(hiql.act_towards)
loss = jax.jit(rdhrl.rdhrl_loss)


REGION_STATES = np.array([[1.0, 1.0], [5.0, 5.0], [9.0, 9.0]], np.float32)  # three regions' representatives
CENTERS = np.array([[1.0, 1.0], [5.0, 5.0], [9.0, 9.0], [15.0, 15.0]], np.float32)  # cluster 3 is no region
SPEC = Spec(
    2,
    2,
    {
        "region_states": REGION_STATES,
        "goal_dims": [0, 1],
        "cluster_centers": CENTERS,
        "region_class": np.array([0, 1, 2, -1], np.int32),
    },
)


@functools.cache
def _cached_state(name: str, overrides: tuple) -> object:
    return rdhrl.init(jax.random.PRNGKey(0), SPEC, config(name, **dict(overrides)))


def toy_state(name: str, **overrides) -> object:
    """An untrained smoke state; direct_goal_steps=0 (pure Eq. 7) unless overridden."""
    return _cached_state(name, tuple(sorted({"direct_goal_steps": 0, **overrides}.items())))


def perturb(state, module: str):
    params = dict(state.params)
    params[module] = jax.tree.map(
        lambda x: x + 0.5 * jnp.sign(jnp.sin(jnp.arange(x.size) + 1.0)).reshape(x.shape), params[module]
    )
    return state.replace(params=params)


OBS = jax.random.uniform(jax.random.PRNGKey(7), (6, 2), minval=0.0, maxval=20.0)
GOALS = jax.random.uniform(jax.random.PRNGKey(8), (6, 2), minval=0.0, maxval=20.0)
KEY = jax.random.PRNGKey(9)


ENTRY_SPEC = Spec(  # regions 0 and 1 entered at two places each in the data, region 2 at one
    2,
    2,
    {
        **SPEC.prepared,
        "entry_states": np.array([[0.0, 1.0], [2.0, 1.0], [5.0, 4.0], [6.0, 6.0], [9.0, 9.0]], np.float32),
        "entry_class": np.array([0, 0, 1, 1, 2], np.int32),
    },
)


def entry_state(**overrides) -> object:
    cfg = config("rdhrl", ti_head="categorical", direct_goal_steps=0, **overrides)
    return rdhrl.init(jax.random.PRNGKey(0), ENTRY_SPEC, cfg)
