"""RD-HRL's acting (algorithms/rdhrl/acting.py): pi^l acts towards g^TI, which is held, re-planned on reaching
it or its region, never the last region again; each variant acts with exactly its piece."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from algorithms import rdhrl
from harness.plugin import Spec
from tests.rdhrl_toys import (
    GOALS,
    KEY,
    OBS,
    REGION_STATES,
    SPEC,
    act,
    act_towards,
    config,
    entry_state,
    perturb,
    toy_state,
)


def test_hp_never_calls_the_high_policy() -> None:
    for name, depends in (("rdhrl-hp", False), ("rdhrl", True)):
        state = toy_state(name)
        a = act(state, OBS, GOALS, KEY, 0.0)
        b = act(perturb(state, "high_actor"), OBS, GOALS, KEY, 0.0)
        assert bool(jnp.any(jnp.abs(a - b) > 1e-6)) == depends, name


def test_rdhrl_acts_towards_the_ti_target() -> None:
    k_act = jax.random.split(KEY)[1]
    for head in ("absolute", "residual", "categorical"):
        state = toy_state("rdhrl", ti_head=head, ti_hold_steps=0)
        out = rdhrl.ti_head_output(state, state.params["ti"], OBS, GOALS)
        g_ti = rdhrl.ti_prediction(state, OBS, out, GOALS)
        if head == "residual":
            raw = rdhrl.ti_network(state.config, SPEC.obs_dim, len(REGION_STATES)).apply(state.params["ti"], OBS, GOALS)
            np.testing.assert_allclose(g_ti, OBS + raw)
        if head == "categorical":
            assert out.shape == (6, 4)  # three regions and g
            key = jax.random.split(KEY)[0]
            g_ti, _ = rdhrl.decision_target(state, OBS, GOALS, key, 0.0, rdhrl.region_of(state, OBS))
        np.testing.assert_allclose(
            act(state, OBS, GOALS, KEY, 0.0), act_towards(state, OBS, g_ti, k_act, 0.0), atol=1e-6
        )
    # the task goal replaces g^TI where V says it is within direct_goal_steps (untrained V ~ 0: 0 steps)
    near = toy_state("rdhrl", ti_head="residual", direct_goal_steps=100)
    target = jax.jit(rdhrl.decision_target)
    np.testing.assert_array_equal(target(near, OBS, GOALS, KEY, 0.0)[0], GOALS)
    params = jax.tree.map(lambda x: x, near.params)  # V ~ -1000: far beyond 100 steps, so g^TI is kept
    params["value"]["params"]["heads"]["Dense_2"]["bias"] = jnp.full((2, 1), -1000.0)
    far = near.replace(params=params)
    g_ti = rdhrl.ti_prediction(far, OBS, rdhrl.ti_head_output(far, params["ti"], OBS, GOALS), GOALS)
    np.testing.assert_allclose(target(far, OBS, GOALS, KEY, 0.0)[0], g_ti, atol=1e-6)


def test_categorical_ti_never_rechooses_the_last_region() -> None:
    """Acting mirrors the region-h targets: the region the agent last entered is masked out, even
    where TI's logits favour it most."""
    state = toy_state("rdhrl", ti_head="categorical", ti_hold_steps=0)
    obs = jnp.array([[1.2, 0.9], [5.1, 5.0], [14.0, 15.0]])  # in regions 0 and 1, and in cluster 3 (no region)
    np.testing.assert_array_equal(rdhrl.region_of(state, obs), [0, 1, -1])
    goals = jnp.full((3, 2), 7.0)
    for region in range(3):
        params = jax.tree.map(lambda x: x, state.params)
        params["ti"]["params"]["Dense_0"]["bias"] = 50.0 * (jnp.arange(4) == region)  # TI wants `region`
        biased = state.replace(params=params)
        memory = rdhrl.act_init(biased, obs, goals)
        memory["last_region"] = jnp.array([-1, -1, region])
        _, memory, targets = rdhrl.act_step(biased, memory, obs, goals, KEY, 0.0)
        np.testing.assert_array_equal(memory["last_region"], [0, 1, region])
        for row, last in enumerate([0, 1, region]):
            chose_it = np.allclose(targets["g^TI"][row], REGION_STATES[region])
            assert chose_it == (last != region), (region, row)


def test_categorical_ti_replans_once_in_the_chosen_region() -> None:
    """The reached test is in the cluster features: being in the chosen region re-plans at once;
    anywhere else g^TI is held (an untrained V, which calls every target near, plays no part)."""
    state = entry_state(ti_hold_steps=100)
    step = jax.jit(rdhrl.act_step)
    start = jnp.array([[15.0, 15.0], [15.0, 15.0]])  # cluster 3: in no region
    goals = jnp.full((2, 2), 7.0)
    memory = rdhrl.act_init(state, start, goals)
    _, memory, _ = step(state, memory, start, goals, KEY, 0.0)  # plans at once (age starts full)
    memory["target_class"] = jnp.array([1, 1])
    _, memory, _ = step(state, memory, jnp.array([[5.1, 5.0], [14.0, 15.0]]), goals, KEY, 0.0)
    np.testing.assert_array_equal(memory["age"], [1, 2])  # row 0 entered region 1: re-planned; row 1 held


def test_categorical_ti_reaches_a_held_entry_in_the_goal_features() -> None:
    """With ti_reached_distance, a held g^TI within that distance (x-y) re-plans although the agent is in
    no region, and its region counts as entered, so it is not chosen again; farther, g^TI is held. Without
    it (0: the default), only being in the region re-plans."""
    obs = jnp.array([[14.0, 15.0], [14.0, 15.0]])  # cluster 3: in no region
    goals = jnp.full((2, 2), 7.0)
    for distance, replanned in [(1.0, [True, False]), (0.0, [False, False])]:
        state = entry_state(ti_hold_steps=100, ti_reached_distance=distance)
        memory = rdhrl.act_init(state, obs, goals)
        memory |= {
            "target": jnp.array([[14.5, 15.0], [14.0, 12.0]]),  # 0.5 and 3.0 away
            "target_class": jnp.array([1, 1]),
            "age": jnp.array([5, 5]),
        }
        _, after, _ = jax.jit(rdhrl.act_step)(state, memory, obs, goals, KEY, 0.0)
        np.testing.assert_array_equal(after["age"] == 1, replanned, err_msg=f"distance {distance}")
        np.testing.assert_array_equal(after["last_region"], np.where(replanned, 1, -1))


def test_gaussian_ti_reaches_a_held_target_in_the_reach_features() -> None:
    """A Gaussian head with ti_reached_distance re-plans once the agent is that near its held g^TI in the
    reach features (dims 0-1 here, as x-y on the ant), whatever the other dims say; farther, or with 0 (the
    default, V's test off here), g^TI is held."""
    spec = Spec(3, 2, {**SPEC.prepared, "goal_dims": [0, 1, 2], "reach_dims": [0, 1]})
    obs, goals = jnp.array([[4.0, 4.0, 0.0], [4.0, 4.0, 0.0]]), jnp.full((2, 3), 9.0)
    targets = jnp.array([[4.5, 4.0, 30.0], [4.0, 7.0, 0.0]])  # 0.5 away in x-y (30 in dim 2), and 3.0
    for distance, replanned in [(1.0, [True, False]), (0.0, [False, False])]:
        cfg = config("rdhrl", ti_hold_steps=100, ti_reached_steps=0.0, ti_reached_distance=distance)
        state = rdhrl.init(jax.random.PRNGKey(0), spec, cfg)
        memory = rdhrl.act_init(state, obs, goals) | {"target": targets, "age": jnp.array([5, 5])}
        _, after, _ = jax.jit(rdhrl.act_step)(state, memory, obs, goals, KEY, 0.0)
        np.testing.assert_array_equal(after["age"] == 1, replanned, err_msg=f"distance {distance}")


def test_ti_target_is_held_until_the_hold_limit() -> None:
    """ti_hold_steps = 3 (no reach test): g^TI is re-planned at steps 0, 3, 6 and kept in between,
    although the observation moves every step; ti_hold_steps = 0 re-plans every step."""
    step = jax.jit(rdhrl.act_step)
    for hold, replans in ((3, [0, 3, 6]), (0, list(range(8)))):
        state = toy_state("rdhrl", ti_head="residual", ti_hold_steps=hold, ti_reached_steps=0.0)
        memory = jax.jit(rdhrl.act_init)(state, OBS, GOALS)
        held = []
        for t in range(8):
            obs = OBS + t
            _, memory, targets = step(state, memory, obs, GOALS, KEY, 0.0)
            fresh, _ = jax.jit(rdhrl.decision_target)(state, obs, GOALS, jax.random.split(KEY)[0], 0.0)
            held.append(np.asarray(targets["g^TI"]))
            if t in replans:
                np.testing.assert_allclose(held[-1], fresh, atol=1e-6)
            else:
                np.testing.assert_array_equal(held[-1], held[-2])
                assert not np.allclose(held[-1], fresh)


def test_ti_target_is_replanned_once_reached() -> None:
    """With holding, V saying g^TI is within ti_reached_steps re-plans at once (untrained V ~ 0 steps)."""
    state = toy_state("rdhrl", ti_head="residual", ti_hold_steps=100, ti_reached_steps=1e9)
    memory = rdhrl.act_init(state, OBS, GOALS)
    _, memory, _ = rdhrl.act_step(state, memory, OBS, GOALS, KEY, 0.0)
    _, memory, targets = rdhrl.act_step(state, memory, OBS + 1, GOALS, KEY, 0.0)
    np.testing.assert_allclose(
        targets["g^TI"], rdhrl.decision_target(state, OBS + 1, GOALS, jax.random.split(KEY)[0], 0.0)[0], atol=1e-6
    )
    assert int(memory["age"].max()) == 1


def test_rdhrl_ti_acts_like_hiql() -> None:
    state = toy_state("rdhrl-ti")
    assert "ti" not in state.params
    np.testing.assert_allclose(act(state, OBS, GOALS, KEY, 0.0), act_towards(state, OBS, GOALS, KEY, 0.0), atol=1e-6)


def test_act_is_jittable_batched_and_stochastic() -> None:
    for name in ("rdhrl", "rdhrl-hp", "rdhgcbc"):
        state = toy_state(name)
        a0 = act(state, OBS, GOALS, KEY, 0.0)
        a1 = act(state, OBS, GOALS, KEY, 1.0)
        assert a0.shape == (6, 2) and bool(jnp.all(jnp.abs(a1) <= 1.0)) and not np.allclose(a0, a1)
    one = act(toy_state("rdhrl"), OBS[0], GOALS[0], KEY, 0.0)  # a single unbatched observation too
    assert one.shape == (2,)
