"""RD-HRL's TE (algorithms/rdhrl/te.py): the TE batches checked by hand (Eq. 8-9, from entries and from every
state), the data-error rows, no cross-trajectory pairs for RD-HRL-CU, and the step counts from V and TE."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from algorithms import rdhrl
from harness.data.samplers import device_tables
from tests.rdhrl_toys import EPISODE, TOY_NEXT_ENTRY, TOY_TE, config, perturb, sample, toy_state, toy_tables


def test_te_pairs_follow_eq_8_and_9() -> None:
    cfg = config("rdhrl", batch_size=2048)
    b = jax.tree.map(np.asarray, sample(jax.random.PRNGKey(0), toy_tables(), cfg))
    t1, t2p, t2, g = b["te_indices"], b["te_next_entry"], b["te_target_index"], b["te_goal_index"]
    assert set(t1.tolist()) == set(TOY_TE)
    for a in TOY_TE:
        nxt, entries = TOY_TE[a]
        assert set(t2p[t1 == a].tolist()) == {nxt}
        assert set(t2[t1 == a].tolist()) == entries  # any trajectory's entry state of z_{i+1}
    np.testing.assert_array_equal(b["te_distance"], t2p - t1)
    np.testing.assert_array_equal(b["te_observations"][:, 0], t1)
    np.testing.assert_array_equal(b["te_next_observations"][:, 0], t2)
    np.testing.assert_array_equal(b["te_goals"][:, 0], g)
    # Eq. 9 by hand for t1 = 0 (t2' = 3): goals 0..3 are reached on [t1, t2'], 4.. and other episodes not
    at0 = t1 == 0
    reached = b["te_reached"]
    np.testing.assert_array_equal(reached[at0], (g[at0] <= 3).astype(np.float32))
    assert {0.0, 1.0} <= set(reached[at0].tolist())
    np.testing.assert_array_equal(reached, ((g >= t1) & (g <= t2p)).astype(np.float32))
    # HIQL's value_loss multiplies masks by gamma: gamma * mask = gamma^d (1 - reached)
    np.testing.assert_allclose(
        cfg.discount * b["te_masks"], cfg.discount ** b["te_distance"] * (1 - reached), rtol=1e-5
    )
    # te_reward="negative": -1 per step until the goal (k = g - t1) or over the whole macro-step (k = d)
    k = np.where(reached > 0, g - t1, b["te_distance"])
    np.testing.assert_allclose(b["te_rewards"], -(1 - cfg.discount**k) / (1 - cfg.discount), rtol=1e-5)
    paper = jax.tree.map(
        np.asarray, sample(jax.random.PRNGKey(0), toy_tables(), config("rdhrl", batch_size=2048, te_reward="paper"))
    )
    np.testing.assert_array_equal(paper["te_rewards"], paper["te_reached"])  # Eq. 9 literally
    cross = EPISODE[t2] != EPISODE[t1]
    np.testing.assert_array_equal(b["te_cross"], cross.astype(np.float32))
    assert 0.3 < cross.mean() < 0.7  # 2 entries per region, one on another trajectory


# te_starts="every-state": every step with a next entry on its own trajectory (A 0-4, B 7, C 12-14)
TOY_EVERY_START = [0, 1, 2, 3, 4, 7, 12, 13, 14]


TOY_ENTRY_STATES = {3: {3, 8}, 5: {5, 13}, 8: {3, 8}, 13: {5, 13}, 15: {0, 15}}  # t2' -> z_{i+1}'s entry states


def test_te_from_every_state_ends_its_macro_step_at_the_next_entry() -> None:
    """te_starts="every-state": s_{t1} is any step with a next entry on its trajectory, entry or not; the
    macro-step ends at that entry t2' (d = t2' - t1, Eq. 9's reward over [t1, t2']) and bootstraps from any
    trajectory's entry of its region, as from an entry start."""
    cfg = config("rdhrl", batch_size=4096, te_starts="every-state")
    b = jax.tree.map(np.asarray, sample(jax.random.PRNGKey(0), toy_tables(), cfg))
    t1, t2p, t2, g = b["te_indices"], b["te_next_entry"], b["te_target_index"], b["te_goal_index"]
    assert set(t1.tolist()) == set(TOY_EVERY_START)
    np.testing.assert_array_equal(t2p, np.array(TOY_NEXT_ENTRY)[t1])
    np.testing.assert_array_equal(b["te_distance"], t2p - t1)
    for start in TOY_EVERY_START:
        assert set(t2[t1 == start].tolist()) == TOY_ENTRY_STATES[TOY_NEXT_ENTRY[start]], start
    off = t1 == 1  # a non-entry step: 1 -> 3 (d 2), goals 1..3 reached on the way
    assert set(b["te_distance"][off].tolist()) == {2}
    np.testing.assert_array_equal(b["te_reached"][off], ((g[off] >= 1) & (g[off] <= 3)).astype(np.float32))
    k = np.where(b["te_reached"] > 0, g - t1, b["te_distance"])
    np.testing.assert_allclose(b["te_rewards"], -(1 - cfg.discount**k) / (1 - cfg.discount), rtol=1e-5)


def test_data_error_rows_and_their_errors_by_hand() -> None:
    """TE's and V's error against the data: half the rows are region entries, half uniform steps (off-entry
    where they are no entry), each with a future goal of its own trajectory and the data's discounted step
    count -(1 - gamma^k) / (1 - gamma); the errors are the masked means of estimate - that count."""
    cfg = config("rdhrl", batch_size=512)
    b = jax.tree.map(np.asarray, sample(jax.random.PRNGKey(5), toy_tables(), cfg))
    t, g = b["data_observations"][:, 0].astype(int), b["data_goals"][:, 0].astype(int)
    entries = {0, 3, 5, 8, 13, 15}
    assert set(t[:256].tolist()) == entries and len(set(t[256:].tolist()) - entries) > 5
    np.testing.assert_array_equal(b["data_at_entry"], np.isin(t, list(entries)).astype(np.float32))
    np.testing.assert_array_equal(b["data_off_entry"], 1.0 - b["data_at_entry"])
    assert (EPISODE[g] == EPISODE[t]).all() and (g >= t).all()
    np.testing.assert_allclose(b["data_values"], -(1 - cfg.discount ** (g - t)) / (1 - cfg.discount), rtol=1e-5)
    state = perturb(toy_state("rdhrl"), "te")
    errors = rdhrl.data_errors(state, b)
    te = np.asarray(rdhrl.te_values(state.config, state.params["te"], b["data_observations"], b["data_goals"]))
    for where in ("at_entry", "off_entry"):
        mask = b[f"data_{where}"] > 0
        np.testing.assert_allclose(
            errors[f"te_data_error_{where}"], np.abs(te - b["data_values"])[mask].mean(), rtol=1e-4
        )
        np.testing.assert_allclose(errors[f"te_data_bias_{where}"], (te - b["data_values"])[mask].mean(), rtol=1e-4)
    assert {"v_data_error_at_entry", "v_data_error_off_entry"} <= set(errors)
    assert "v_data_error_at_entry" not in rdhrl.data_errors(toy_state("rdhgcbc"), b)  # no V to measure


def test_cu_never_crosses_trajectories(smoke_data) -> None:
    ds, prep = smoke_data
    tables = device_tables(ds, dict(prep.tables))
    key = jax.random.PRNGKey(1)
    cross = sample(key, tables, config("rdhrl", batch_size=512))["te_cross"]
    assert float(cross.mean()) > 0.2  # regions are shared between trajectories in the stitch data
    cu = sample(key, tables, config("rdhrl-cu", batch_size=512))
    assert float(cu["te_cross"].sum()) == 0
    np.testing.assert_array_equal(cu["te_target_index"], cu["te_next_entry"])
    np.testing.assert_array_equal(cu["te_next_observations"], ds.observations[np.asarray(cu["te_next_entry"])])


def test_steps_from_value_and_te_invert_the_discounted_sums() -> None:
    k = jnp.array([0.0, 1.0, 10.0, 200.0])
    gamma = 0.99
    np.testing.assert_allclose(rdhrl.steps_from_value(-(1 - gamma**k) / (1 - gamma), gamma), k, rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose(rdhrl.steps_from_te(gamma**k, gamma), k, rtol=1e-3, atol=1e-3)
