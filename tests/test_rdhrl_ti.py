"""RD-HRL's TI (algorithms/rdhrl/ti.py): the pi^h targets by hand (Eq. 10 literally, 2H, region-h with the goal
clip), the TI weights, the Gaussian and categorical heads' g^TI, and the TI loss's weights and baseline."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from algorithms import rdhrl
from tests.rdhrl_toys import (
    GOALS,
    KEY,
    OBS,
    REGION_STATES,
    TOY_FAR_ENTRY,
    TOY_FAR_VALID,
    TOY_LABELS,
    TOY_NEXT_ENTRY,
    act,
    act_towards,
    config,
    entry_state,
    perturb,
    sample,
    toy_state,
    toy_tables,
)


@pytest.mark.parametrize("name", ["rdhrl-paper", "rdhrl-tre"])
def test_ti_targets_literal_and_2h(name: str) -> None:
    """Eq. 10 read literally (next entry strictly after t, the episode end if none) and RD-HRL-TRE's
    s_{min(t+2H, end)}, without goal clipping: every sample has a target."""
    cfg = config(name, batch_size=512, waysteps=2, ti_goal_clip=False)
    b = jax.tree.map(np.asarray, sample(jax.random.PRNGKey(2), toy_tables(), cfg))
    idx = b["indices"]
    end = np.array([6] * 7 + [11] * 5 + [15] * 4)[idx]
    z = np.array(TOY_NEXT_ENTRY)[idx] if name == "rdhrl-paper" else np.minimum(idx + 4, end)
    np.testing.assert_array_equal(b["ti_target_index"], z)
    np.testing.assert_array_equal(b["ti_targets"][:, 0], z)
    np.testing.assert_array_equal(b["ti_distance"], z - idx)
    np.testing.assert_array_equal(b["subgoal_targets"][:, 0], np.minimum(idx + 2, z))
    np.testing.assert_array_equal(b["ti_high_goals"][:, 0], z)
    assert b["ti_valid"].min() == 1.0
    fallback = np.isin(idx, [5, 6, 8, 9, 10, 11, 15]) if name == "rdhrl-paper" else np.zeros_like(idx, bool)
    np.testing.assert_array_equal(b["ti_fallback"], fallback.astype(np.float32))  # no next entry: the end


def test_ti_targets_region_h_with_goal_clip() -> None:
    """The default: first entry of another region >= H ahead; g itself where the own trajectory
    reaches g first; no target (masked, pi^h on HIQL's pair) where neither exists."""
    cfg = config("rdhrl", batch_size=2048, waysteps=2, high_p_randomgoal=0.3)
    b = jax.tree.map(np.asarray, sample(jax.random.PRNGKey(3), toy_tables(), cfg))
    idx, goal, random = b["indices"], b["high_actor_goal_index"], b["high_actor_random"]
    far, far_valid = np.array(TOY_FAR_ENTRY)[idx], np.array(TOY_FAR_VALID)[idx]
    to_goal = ~random & (~far_valid | (goal <= far))
    z = np.where(to_goal, goal, far)
    valid = far_valid | to_goal
    assert to_goal.any() and (far_valid & ~to_goal).any() and (~valid).any()  # all three cases drawn
    np.testing.assert_array_equal(b["ti_to_goal"], to_goal.astype(np.float32))
    np.testing.assert_array_equal(b["ti_valid"], valid.astype(np.float32))
    np.testing.assert_array_equal(b["ti_target_index"][valid], z[valid])
    np.testing.assert_array_equal(b["ti_label"][valid], np.where(to_goal, 3, TOY_LABELS[z])[valid])  # class 3 = g
    np.testing.assert_array_equal(b["ti_high_goals"][valid, 0], z[valid])
    np.testing.assert_array_equal(b["subgoal_targets"][valid, 0], np.minimum(idx + 2, z)[valid])
    np.testing.assert_array_equal(b["ti_high_goals"][~valid], b["high_actor_goals"][~valid])
    np.testing.assert_array_equal(b["subgoal_targets"][~valid], b["high_actor_targets"][~valid])


def test_ti_weights() -> None:
    adv, d = jnp.array([10.0, 10.0, -5.0, 400.0]), jnp.array([10, 40, 5, 40])
    per_step = rdhrl.ti_weights(adv, d, config("rdhrl", ti_alpha=2.0))
    np.testing.assert_allclose(per_step, np.minimum(np.exp(2.0 * np.array([1.0, 0.25, -1.0, 10.0])), 100.0), rtol=1e-5)
    literal = rdhrl.ti_weights(adv, d, config("rdhrl", ti_weighting="beta-d", ti_alpha=0.9))
    np.testing.assert_allclose(
        literal, np.minimum(np.exp(0.9 ** np.array([10, 40, 5, 40]) * np.array(adv)), 100.0), rtol=1e-5
    )


def test_ti_project_moves_a_gaussian_g_ti_onto_its_nearest_entry() -> None:
    """ti_project="nearest-entry": the planned g^TI is the region entry state nearest the head's g^TI (SPEC's
    entries are its region states), acting goes towards it, and "none" (the default) acts on the head's g^TI."""
    k_act = jax.random.split(KEY)[1]
    for head in ("absolute", "residual"):
        plain = toy_state("rdhrl", ti_head=head, ti_hold_steps=0)
        assert plain.config.ti_project == "none"
        g_ti = np.asarray(rdhrl.decision_target(plain, OBS, GOALS, KEY, 0.0)[0])
        projected = plain.replace(config=dataclasses.replace(plain.config, ti_project="nearest-entry"))  # acting only
        want = REGION_STATES[np.argmin(np.square(g_ti[:, None] - REGION_STATES).sum(-1), -1)]
        np.testing.assert_array_equal(jax.jit(rdhrl.decision_target)(projected, OBS, GOALS, KEY, 0.0)[0], want)
        assert not np.allclose(g_ti, want)
        got = act(projected, OBS, GOALS, KEY, 0.0)
        np.testing.assert_allclose(got, act_towards(projected, OBS, jnp.asarray(want), k_act, 0.0), atol=1e-6)


def test_onto_entries_measures_each_dim_in_its_std_over_the_entries() -> None:
    """[0.9, 55] is nearest [0, 100] in plain units, nearest [1, 0] once each dim is divided by its std over
    the entries (0.47 and 47)."""
    entries = jnp.array([[0.0, 0.0], [0.0, 100.0], [1.0, 0.0]])
    state = toy_state("rdhrl", ti_head="residual", ti_hold_steps=0)
    state = state.replace(constants={**state.constants, "entry_states": entries})
    points = jnp.array([[0.9, 55.0], [0.1, 90.0], [0.2, 1.0]])
    np.testing.assert_array_equal(rdhrl.onto_entries(state, points), [[1.0, 0.0], [0.0, 100.0], [0.0, 0.0]])


def test_categorical_ti_chooses_a_region_or_the_goal() -> None:
    logits = jnp.array([[5.0, 0, 0, 0], [0, 0, 5.0, 0], [0, 0, 0, 5.0]])
    goals = jnp.full((3, 2), 7.0)
    medoid = toy_state("rdhrl", ti_head="categorical", ti_entry="medoid")
    np.testing.assert_array_equal(rdhrl.ti_prediction(medoid, goals, logits, goals), [[1, 1], [9, 9], [7, 7]])
    out, _ = jax.jit(rdhrl.decision_target)(medoid, OBS, GOALS, KEY, 0.0)  # arg-max class at temperature 0
    candidates = np.concatenate([REGION_STATES[None].repeat(6, 0), np.asarray(GOALS)[:, None]], axis=1)
    assert all(any(np.allclose(o, c) for c in cs) for o, cs in zip(np.asarray(out), candidates))


def test_categorical_ti_places_the_chosen_regions_nearest_entry() -> None:
    """What pi^h receives for a chosen region is its data entry nearest the agent (x-y), or g."""
    obs = jnp.array([[3.0, 1.0], [-1.0, 1.0], [7.0, 7.0], [7.0, 7.0]])
    classes = jnp.array([0, 0, 1, 3])  # 3 = |Z|: the goal
    goals = jnp.full((4, 2), 20.0)
    near = rdhrl.ti_choice(entry_state(), obs, goals, classes)
    np.testing.assert_array_equal(near, [[2, 1], [0, 1], [6, 6], [20, 20]])
    medoid = rdhrl.ti_choice(entry_state(ti_entry="medoid"), obs, goals, classes)
    np.testing.assert_array_equal(medoid, [[1, 1], [1, 1], [5, 5], [20, 20]])


def test_each_regions_entries_are_listed_in_data_order() -> None:
    """nearest_entry compares only the chosen region's entries: their indices, in data order (the first
    nearest wins ties, as an argmin over all entries would), padded with -1; a region without entries and
    entries outside Z (class -1) are in no row."""
    table = rdhrl.entries_by_class(np.array([0, 2, 0, -1, 2, 2]), 3)
    np.testing.assert_array_equal(table, [[0, 2, -1], [-1, -1, -1], [1, 4, 5]])
    tie = rdhrl.ti_choice(entry_state(), jnp.array([[1.0, 1.0]]), jnp.zeros((1, 2)), jnp.array([0]))
    np.testing.assert_array_equal(tie, [[0, 1]])  # [0, 1] and [2, 1] are equally near: the first


def test_categorical_goal_rows_weigh_one() -> None:
    """Goal-clip rows (class g) are imitated with weight 1, whatever TE's advantage says."""
    state = perturb(toy_state("rdhrl", ti_head="categorical"), "te")
    batch = {
        "observations": OBS,
        "high_actor_goals": GOALS,
        "ti_targets": GOALS,
        "ti_valid": jnp.ones(6),
        "ti_distance": jnp.full(6, 10),
        "ti_label": jnp.full(6, 3),
        "ti_to_goal": jnp.ones(6),
        "ti_fallback": jnp.zeros(6),
    }
    loss, metrics = rdhrl.ti_loss(state.params, state, batch)
    out = rdhrl.ti_head_output(state, state.params["ti"], OBS, GOALS)
    np.testing.assert_allclose(loss, -jax.nn.log_softmax(out)[:, 3].mean(), rtol=1e-6)
    assert abs(float(metrics["ti_adv"])) > 0.1  # the advantage weights would not have been 1
    np.testing.assert_allclose(metrics["ti_goal_weight_share"], 1.0)


def _goal_rows_batch() -> dict:
    return {
        "observations": OBS,
        "high_actor_goals": GOALS,
        "ti_targets": GOALS,
        "ti_valid": jnp.ones(6),
        "ti_distance": jnp.arange(6) + 5,
        "ti_label": jnp.full(6, 3),
        "ti_to_goal": jnp.ones(6),
        "ti_fallback": jnp.zeros(6),
    }


def test_categorical_goal_class_weighs_by_eq_10() -> None:
    """ti_goal_class_weight="eq10": a class-g row's weight is Eq. 10's, exp(ti_alpha A^TI / d) clipped, with
    A^TI = TE(g, g) - TE(s_t, g) and TE(g, g) := 0 (HIQL's scale), not 1 and not the network's TE(g, g)."""
    state = perturb(toy_state("rdhrl", ti_head="categorical", ti_goal_class_weight="eq10"), "te")
    batch = _goal_rows_batch()
    loss, _ = rdhrl.ti_loss(state.params, state, batch)
    te_here = rdhrl.te_values(state.config, state.params["te"], OBS, GOALS)
    weights = rdhrl.ti_weights(0.0 - te_here, batch["ti_distance"], state.config)
    assert float(jnp.abs(weights - 1.0).max()) > 0.1  # the weights are not all 1
    out = rdhrl.ti_head_output(state, state.params["ti"], OBS, GOALS)
    np.testing.assert_allclose(loss, -(weights * jax.nn.log_softmax(out)[:, 3]).mean(), rtol=1e-5)


def test_ti_baseline_from_v_reads_v_at_s_t() -> None:
    """ti_baseline="value": A^TI = TE(s_z, g) - V(s_t, g): the TI loss then moves with V; with "te" it does not."""
    batch = {**_goal_rows_batch(), "ti_to_goal": jnp.zeros(6), "ti_targets": OBS + 1.0}
    for baseline, reads_v in (("value", True), ("te", False)):
        state = toy_state("rdhrl", ti_baseline=baseline)
        before = float(rdhrl.ti_loss(state.params, state, batch)[0])
        after = float(rdhrl.ti_loss(perturb(state, "value").params, state, batch)[0])
        assert (abs(before - after) > 1e-6) == reads_v, baseline


def test_literal_ti_weights_use_their_own_beta() -> None:
    """rdhrl-paper: Eq. 10's exp(beta^d A) with its own beta (ti_alpha = 1: beta^d = 1, whatever the task's AWR
    temperature); beta = None falls back to that temperature, with beta^d capped."""
    adv, d = jnp.array([1e-3, -1e-3, 1e-4]), jnp.array([2, 3, 9])
    cfg = config("rdhrl-paper", high_alpha=3.0)
    np.testing.assert_allclose(rdhrl.ti_weights(adv, d, cfg), np.exp(np.asarray(adv)), rtol=1e-5)
    awr = config("rdhrl-paper", high_alpha=3.0, ti_alpha=None)
    beta_d = np.minimum(3.0 ** np.array([2, 3, 9]), rdhrl.TI_TEMPERATURE_CAP)
    np.testing.assert_allclose(rdhrl.ti_weights(adv, d, awr), np.exp(beta_d * np.asarray(adv)), rtol=1e-5)
