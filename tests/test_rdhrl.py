"""RD-HRL family (algorithms/rdhrl/): TE/TI sampling checked by hand (Eq. 8-10), each variant
changes exactly its piece, every variant trains under the Trainer, and RD-HRL learns on the real env."""

from __future__ import annotations

import dataclasses
import functools
import typing

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from algorithms import hiql, rdhrl
from harness.data.dataset import GoalDataset
from harness.data.samplers import device_tables
from harness.errors import HarnessError
from harness.plugin import Spec
from harness.registry import get_algorithm
from harness.train import Trainer, init_state
from tests.fixed_goals import FixedGoals, RandomActions

VARIANTS = ("rdhrl", "rdhrl-tre", "rdhrl-hp", "rdhrl-te", "rdhrl-cu", "rdhrl-ti", "rdhgcbc")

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


@pytest.fixture(scope="module")
def smoke_data(medium_stitch: GoalDataset) -> tuple[GoalDataset, object]:
    """The real tiny pointmaze stitch dataset (conftest) and its TRE tables, one prepare for all variants."""
    return medium_stitch, rdhrl.prepare(medium_stitch, config("rdhrl"))


# ---------------------------------------------------------------- TRE / prepare


def test_tre_tables_on_the_toy() -> None:
    tables, info, _ = rdhrl.tre_tables(TOY_LABELS, TOY_ENDS, 6, 2, waysteps=2)
    assert info["regions"] == [0, 1, 2] and info["n_regions"] == 3
    assert tables["next_entry_index"].tolist() == TOY_NEXT_ENTRY
    assert tables["far_entry_index"].tolist() == TOY_FAR_ENTRY
    assert tables["far_entry_valid"].tolist() == TOY_FAR_VALID
    assert tables["region_class"].tolist() == [0, 1, 2, -1, -1, -1]
    assert sorted(tables["te_start_index"].tolist()) == sorted(TOY_TE)
    ptr, idx = tables["region_entry_ptr"], tables["region_entry_idx"]
    assert [idx[ptr[r] : ptr[r + 1]].tolist() for r in range(3)] == [[0, 15], [3, 8], [5, 13]]


def test_tre_errors_are_one_line() -> None:
    with pytest.raises(HarnessError, match="no transition region .*more than 3 future clusters.*<= 3"):
        rdhrl.tre_tables(TOY_LABELS, TOY_ENDS, 6, 4, waysteps=2)  # cluster 1 has the most futures: 3
    labels = np.array([0, 1, 2, 2, 0, 3, 2, 2, 1])  # Z = {2} (futures {2, 0, 1}), entered once per episode
    ends = np.zeros(9, dtype=bool)
    ends[[4, 8]] = True
    with pytest.raises(HarnessError, match="no trajectory enters two") as exc:
        rdhrl.tre_tables(labels, ends, 4, 3, waysteps=2)
    assert "\n" not in str(exc.value)


def test_prepare_on_real_data(smoke_data) -> None:
    ds, prep = smoke_data
    assert prep.info["n_clusters"] == 60 and 0 < prep.info["n_regions"] <= 60
    for key in ("labels", "next_entry_index", "has_next_entry"):
        assert prep.tables[key].shape == (ds.size,)
    assert prep.tables["region_entry_ptr"].shape == (61,)
    with pytest.raises(HarnessError, match="min_future_clusters"):  # what prepare raises on the same labels
        rdhrl.tre_tables(prep.tables["labels"], ds.episode_ends, 60, 1000, waysteps=25)


def test_prepare_chooses_n_automatically(smoke_data) -> None:
    ds, _ = smoke_data
    small = GoalDataset(
        ds.observations[:1000],
        ds.actions[:1000],
        ds.next_observations[:1000],
        np.concatenate([ds.episode_ends[:999], [True]]),
        ds.goal_dims,
    )
    prep = rdhrl.prepare(
        small, config("rdhrl", n_clusters=None, n_clusters_candidates=(4, 8, 12, 16), min_future_clusters=2)
    )
    assert prep.info["n_clusters"] == 12  # App. C rule: the only third difference belongs to N_2
    assert len(prep.info["wcss"]) == 4 and prep.info["n_clusters_candidates"] == [4, 8, 12, 16]


def test_cluster_features_choose_the_dims_k_means_sees() -> None:
    obs = np.zeros((4, 5), np.float32)
    ends = np.array([False, False, False, True])
    ant = GoalDataset(obs, np.zeros((4, 2)), obs, ends, None, meta={"maze_map": [[0]]})  # full-state goals
    point = GoalDataset(obs, np.zeros((4, 2)), obs, ends, (0, 1))  # no maze
    assert rdhrl.cluster_dims(ant, config("rdhrl")) == [0, 1, 2, 3, 4]  # "goal": all, as goals are full states
    assert rdhrl.cluster_dims(ant, config("rdhrl", cluster_features="xy")) == [0, 1]
    assert rdhrl.cluster_dims(point, config("rdhrl")) == [0, 1]
    assert rdhrl.cluster_dims(point, config("rdhrl", cluster_features="full")) == [0, 1, 2, 3, 4]
    with pytest.raises(HarnessError, match="needs a maze dataset") as exc:
        rdhrl.cluster_dims(point, config("rdhrl", cluster_features="xy"))
    assert "\n" not in str(exc.value)
    with pytest.raises(HarnessError, match="cluster_features must be 'goal', 'full', 'xy' or 'suite:NAME' .*got 'pos'"):
        config("rdhrl", cluster_features="pos")


@pytest.mark.parametrize(
    "overrides, expected",
    [
        ({"cluster_features": "suite:"}, "cluster_features must be 'goal', 'full', 'xy' or 'suite:NAME' "),
        ({"ti_head": "categorical", "ti_target": "2H"}, "ti_head='categorical' chooses among regions"),
        ({"ti_advantage": "value", "train_value": False}, "ti_advantage='value' needs train_value=True"),
        ({"ti_head": "categorical", "ti_project": "nearest-entry"}, "ti_project moves a Gaussian head's g^TI"),
        ({"ti_goal_class_weight": "eq10"}, "ti_goal_class_weight weighs the categorical head's class g"),
        ({"ti_baseline": "value", "te_reward": "paper"}, "ti_baseline='value' needs train_value=True and te_reward"),
        ({"te_starts": "all"}, "rdhrl: te_starts must be 'entries' or 'every-state'; got 'all'"),
        ({"te_reward": "papr"}, "rdhrl: te_reward must be 'negative' or 'paper'; got 'papr'"),  # the engine's
    ],
)
def test_bad_configs_are_one_line(overrides: dict, expected: str) -> None:
    """RD-HRL's own checks (config.validate: the "suite:NAME" form, combinations that cannot work) and the
    engine's check of its Literal switches, each one line where the config is made."""
    assert config("rdhrl", cluster_features="suite:task").cluster_features == "suite:task"
    with pytest.raises(HarnessError) as exc:
        config("rdhrl", **overrides)
    assert expected in str(exc.value) and "\n" not in str(exc.value)


# ---------------------------------------------------------------- TE batches (Eq. 8-9)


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
    state = _perturb(_state("rdhrl"), "te")
    errors = rdhrl.data_errors(state, b)
    te = np.asarray(rdhrl.te_values(state.config, state.params["te"], b["data_observations"], b["data_goals"]))
    for where in ("at_entry", "off_entry"):
        mask = b[f"data_{where}"] > 0
        np.testing.assert_allclose(
            errors[f"te_data_error_{where}"], np.abs(te - b["data_values"])[mask].mean(), rtol=1e-4
        )
        np.testing.assert_allclose(errors[f"te_data_bias_{where}"], (te - b["data_values"])[mask].mean(), rtol=1e-4)
    assert {"v_data_error_at_entry", "v_data_error_off_entry"} <= set(errors)
    assert "v_data_error_at_entry" not in rdhrl.data_errors(_state("rdhgcbc"), b)  # no V to measure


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


# ---------------------------------------------------------------- TI / pi^h targets (Eq. 10, 3)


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


def test_far_region_entries_skip_reentries() -> None:
    """A re-entry of the region t last entered is never the target: 0 (z0) -> 2 (z0 again) -> 4 (z2)."""
    from algorithms.common.transition_regions import extract_skeletons, far_region_entries

    labels = np.array([0, 1, 0, 1, 2, 2])
    ends = np.zeros(6, bool)
    ends[-1] = True
    skeleton = extract_skeletons(labels, np.array([True, False, True]), ends)
    assert skeleton.entry_index.tolist() == [0, 2, 4]
    index, valid = far_region_entries(skeleton, ends, 1)
    assert index.tolist() == [4, 4, 4, 4, 5, 5] and valid.tolist() == [True] * 4 + [False] * 2


def test_ti_weights() -> None:
    adv, d = jnp.array([10.0, 10.0, -5.0, 400.0]), jnp.array([10, 40, 5, 40])
    per_step = rdhrl.ti_weights(adv, d, config("rdhrl", ti_alpha=2.0))
    np.testing.assert_allclose(per_step, np.minimum(np.exp(2.0 * np.array([1.0, 0.25, -1.0, 10.0])), 100.0), rtol=1e-5)
    literal = rdhrl.ti_weights(adv, d, config("rdhrl", ti_weighting="beta-d", ti_alpha=0.9))
    np.testing.assert_allclose(
        literal, np.minimum(np.exp(0.9 ** np.array([10, 40, 5, 40]) * np.array(adv)), 100.0), rtol=1e-5
    )


# ---------------------------------------------------------------- each variant changes its piece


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


def _state(name: str, **overrides) -> object:
    """An untrained smoke state; direct_goal_steps=0 (pure Eq. 7) unless overridden."""
    return _cached_state(name, tuple(sorted({"direct_goal_steps": 0, **overrides}.items())))


def _perturb(state, module: str):
    params = dict(state.params)
    params[module] = jax.tree.map(
        lambda x: x + 0.5 * jnp.sign(jnp.sin(jnp.arange(x.size) + 1.0)).reshape(x.shape), params[module]
    )
    return state.replace(params=params)


OBS = jax.random.uniform(jax.random.PRNGKey(7), (6, 2), minval=0.0, maxval=20.0)
GOALS = jax.random.uniform(jax.random.PRNGKey(8), (6, 2), minval=0.0, maxval=20.0)
KEY = jax.random.PRNGKey(9)


def test_hp_never_calls_the_high_policy() -> None:
    for name, depends in (("rdhrl-hp", False), ("rdhrl", True)):
        state = _state(name)
        a = act(state, OBS, GOALS, KEY, 0.0)
        b = act(_perturb(state, "high_actor"), OBS, GOALS, KEY, 0.0)
        assert bool(jnp.any(jnp.abs(a - b) > 1e-6)) == depends, name


def test_rdhrl_acts_towards_the_ti_target() -> None:
    k_act = jax.random.split(KEY)[1]
    for head in ("absolute", "residual", "categorical"):
        state = _state("rdhrl", ti_head=head, ti_hold_steps=0)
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
    near = _state("rdhrl", ti_head="residual", direct_goal_steps=100)
    target = jax.jit(rdhrl.decision_target)
    np.testing.assert_array_equal(target(near, OBS, GOALS, KEY, 0.0)[0], GOALS)
    params = jax.tree.map(lambda x: x, near.params)  # V ~ -1000: far beyond 100 steps, so g^TI is kept
    params["value"]["params"]["heads"]["Dense_2"]["bias"] = jnp.full((2, 1), -1000.0)
    far = near.replace(params=params)
    g_ti = rdhrl.ti_prediction(far, OBS, rdhrl.ti_head_output(far, params["ti"], OBS, GOALS), GOALS)
    np.testing.assert_allclose(target(far, OBS, GOALS, KEY, 0.0)[0], g_ti, atol=1e-6)


def test_ti_project_moves_a_gaussian_g_ti_onto_its_nearest_entry() -> None:
    """ti_project="nearest-entry": the planned g^TI is the region entry state nearest the head's g^TI (SPEC's
    entries are its region states), acting goes towards it, and "none" (the default) acts on the head's g^TI."""
    k_act = jax.random.split(KEY)[1]
    for head in ("absolute", "residual"):
        plain = _state("rdhrl", ti_head=head, ti_hold_steps=0)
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
    state = _state("rdhrl", ti_head="residual", ti_hold_steps=0)
    state = state.replace(constants={**state.constants, "entry_states": entries})
    points = jnp.array([[0.9, 55.0], [0.1, 90.0], [0.2, 1.0]])
    np.testing.assert_array_equal(rdhrl.onto_entries(state, points), [[1.0, 0.0], [0.0, 100.0], [0.0, 0.0]])


def test_categorical_ti_chooses_a_region_or_the_goal() -> None:
    logits = jnp.array([[5.0, 0, 0, 0], [0, 0, 5.0, 0], [0, 0, 0, 5.0]])
    goals = jnp.full((3, 2), 7.0)
    medoid = _state("rdhrl", ti_head="categorical", ti_entry="medoid")
    np.testing.assert_array_equal(rdhrl.ti_prediction(medoid, goals, logits, goals), [[1, 1], [9, 9], [7, 7]])
    out, _ = jax.jit(rdhrl.decision_target)(medoid, OBS, GOALS, KEY, 0.0)  # arg-max class at temperature 0
    candidates = np.concatenate([REGION_STATES[None].repeat(6, 0), np.asarray(GOALS)[:, None]], axis=1)
    assert all(any(np.allclose(o, c) for c in cs) for o, cs in zip(np.asarray(out), candidates))


def test_categorical_ti_never_rechooses_the_last_region() -> None:
    """Acting mirrors the region-h targets: the region the agent last entered is masked out, even
    where TI's logits favour it most."""
    state = _state("rdhrl", ti_head="categorical", ti_hold_steps=0)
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


ENTRY_SPEC = Spec(  # regions 0 and 1 entered at two places each in the data, region 2 at one
    2,
    2,
    {
        **SPEC.prepared,
        "entry_states": np.array([[0.0, 1.0], [2.0, 1.0], [5.0, 4.0], [6.0, 6.0], [9.0, 9.0]], np.float32),
        "entry_class": np.array([0, 0, 1, 1, 2], np.int32),
    },
)


def _entry_state(**overrides) -> object:
    cfg = config("rdhrl", ti_head="categorical", direct_goal_steps=0, **overrides)
    return rdhrl.init(jax.random.PRNGKey(0), ENTRY_SPEC, cfg)


def test_categorical_ti_places_the_chosen_regions_nearest_entry() -> None:
    """What pi^h receives for a chosen region is its data entry nearest the agent (x-y), or g."""
    obs = jnp.array([[3.0, 1.0], [-1.0, 1.0], [7.0, 7.0], [7.0, 7.0]])
    classes = jnp.array([0, 0, 1, 3])  # 3 = |Z|: the goal
    goals = jnp.full((4, 2), 20.0)
    near = rdhrl.ti_choice(_entry_state(), obs, goals, classes)
    np.testing.assert_array_equal(near, [[2, 1], [0, 1], [6, 6], [20, 20]])
    medoid = rdhrl.ti_choice(_entry_state(ti_entry="medoid"), obs, goals, classes)
    np.testing.assert_array_equal(medoid, [[1, 1], [1, 1], [5, 5], [20, 20]])


def test_each_regions_entries_are_listed_in_data_order() -> None:
    """nearest_entry compares only the chosen region's entries: their indices, in data order (the first
    nearest wins ties, as an argmin over all entries would), padded with -1; a region without entries and
    entries outside Z (class -1) are in no row."""
    table = rdhrl.entries_by_class(np.array([0, 2, 0, -1, 2, 2]), 3)
    np.testing.assert_array_equal(table, [[0, 2, -1], [-1, -1, -1], [1, 4, 5]])
    tie = rdhrl.ti_choice(_entry_state(), jnp.array([[1.0, 1.0]]), jnp.zeros((1, 2)), jnp.array([0]))
    np.testing.assert_array_equal(tie, [[0, 1]])  # [0, 1] and [2, 1] are equally near: the first


def test_categorical_ti_replans_once_in_the_chosen_region() -> None:
    """The reached test is in the cluster features: being in the chosen region re-plans at once;
    anywhere else g^TI is held (an untrained V, which calls every target near, plays no part)."""
    state = _entry_state(ti_hold_steps=100)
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
        state = _entry_state(ti_hold_steps=100, ti_reached_distance=distance)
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


def test_categorical_goal_rows_weigh_one() -> None:
    """Goal-clip rows (class g) are imitated with weight 1, whatever TE's advantage says."""
    state = _perturb(_state("rdhrl", ti_head="categorical"), "te")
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
    state = _perturb(_state("rdhrl", ti_head="categorical", ti_goal_class_weight="eq10"), "te")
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
        state = _state("rdhrl", ti_baseline=baseline)
        before = float(rdhrl.ti_loss(state.params, state, batch)[0])
        after = float(rdhrl.ti_loss(_perturb(state, "value").params, state, batch)[0])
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


@pytest.mark.parametrize(
    ("suite", "task"), [("antmaze", "antmaze-large-navigate"), ("pointmaze", "pointmaze-large-stitch")]
)
def test_literal_rdhrl_ignores_the_familys_suite_rows(suite: str, task: str) -> None:
    """rdhrl-paper resolves to the paper's TRE on every task (goal dims, N by App. C, Z = {FDI > 0}) while
    rdhrl takes the suite's TRE rows; both take HIQL's rows (the hierarchical families)."""
    from harness.cell import Cell, resolve_config

    literal = resolve_config(Cell(suite, task, "rdhrl-paper", 0, "cpu", ()))
    default = resolve_config(Cell(suite, task, "rdhrl", 0, "cpu", ()))
    hiql_cfg = resolve_config(Cell(suite, task, "hiql", 0, "cpu", ()))
    assert (literal.cluster_features, literal.n_clusters, literal.min_future_clusters) == ("goal", None, 3)
    assert (default.n_clusters, default.min_future_clusters) != (None, 3)
    assert (literal.high_alpha, literal.waysteps, literal.high_p_randomgoal) == (
        hiql_cfg.high_alpha,
        hiql_cfg.waysteps,
        hiql_cfg.high_p_randomgoal,
    )


def test_ti_target_is_held_until_the_hold_limit() -> None:
    """ti_hold_steps = 3 (no reach test): g^TI is re-planned at steps 0, 3, 6 and kept in between,
    although the observation moves every step; ti_hold_steps = 0 re-plans every step."""
    step = jax.jit(rdhrl.act_step)
    for hold, replans in ((3, [0, 3, 6]), (0, list(range(8)))):
        state = _state("rdhrl", ti_head="residual", ti_hold_steps=hold, ti_reached_steps=0.0)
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
    state = _state("rdhrl", ti_head="residual", ti_hold_steps=100, ti_reached_steps=1e9)
    memory = rdhrl.act_init(state, OBS, GOALS)
    _, memory, _ = rdhrl.act_step(state, memory, OBS, GOALS, KEY, 0.0)
    _, memory, targets = rdhrl.act_step(state, memory, OBS + 1, GOALS, KEY, 0.0)
    np.testing.assert_allclose(
        targets["g^TI"], rdhrl.decision_target(state, OBS + 1, GOALS, jax.random.split(KEY)[0], 0.0)[0], atol=1e-6
    )
    assert int(memory["age"].max()) == 1


def test_rdhrl_ti_acts_like_hiql() -> None:
    state = _state("rdhrl-ti")
    assert "ti" not in state.params
    np.testing.assert_allclose(act(state, OBS, GOALS, KEY, 0.0), act_towards(state, OBS, GOALS, KEY, 0.0), atol=1e-6)


def test_act_is_jittable_batched_and_stochastic() -> None:
    for name in ("rdhrl", "rdhrl-hp", "rdhgcbc"):
        state = _state(name)
        a0 = act(state, OBS, GOALS, KEY, 0.0)
        a1 = act(state, OBS, GOALS, KEY, 1.0)
        assert a0.shape == (6, 2) and bool(jnp.all(jnp.abs(a1) <= 1.0)) and not np.allclose(a0, a1)
    one = act(_state("rdhrl"), OBS[0], GOALS[0], KEY, 0.0)  # a single unbatched observation too
    assert one.shape == (2,)


def test_steps_from_value_and_te_invert_the_discounted_sums() -> None:
    k = jnp.array([0.0, 1.0, 10.0, 200.0])
    gamma = 0.99
    np.testing.assert_allclose(rdhrl.steps_from_value(-(1 - gamma**k) / (1 - gamma), gamma), k, rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose(rdhrl.steps_from_te(gamma**k, gamma), k, rtol=1e-3, atol=1e-3)


def test_advantage_sources(smoke_data) -> None:
    """rdhrl-te: the TI loss ignores TE (it reads V); rdhrl: it reads TE. rdhrl-ti: the pi^h loss reads TE."""
    ds, prep = smoke_data
    # the variants differ only in their losses, so one rdhrl batch serves all three
    batch = sample(jax.random.PRNGKey(4), device_tables(ds, dict(prep.tables)), config("rdhrl", batch_size=32))
    spec = Spec(ds.obs_dim, ds.action_dim, prep.info)  # TI classes = this prepare's regions
    for name, ti_reads_te in (("rdhrl", True), ("rdhrl-te", False)):
        state = rdhrl.init(jax.random.PRNGKey(0), spec, config(name))
        ti_loss = jax.jit(lambda p, b, state=state: rdhrl.ti_loss(p, state, b)[0])
        changed = abs(float(ti_loss(state.params, batch)) - float(ti_loss(_perturb(state, "te").params, batch)))
        assert (changed > 1e-6) == ti_reads_te, name
    state = _state("rdhrl-ti")
    _, m = loss(state.params, state, batch)
    _, mp = loss(_perturb(state, "te").params, state, batch)
    assert abs(float(m["high_actor_loss"]) - float(mp["high_actor_loss"])) > 1e-6


def test_each_ti_head_value_is_one_head_object() -> None:
    """The ti_head switch's Literal values and the head objects it selects are the same set of names."""
    from algorithms.rdhrl.ti import TI_HEADS

    assert set(TI_HEADS) == set(typing.get_args(typing.get_type_hints(rdhrl.RDHRLConfig)["ti_head"]))


def test_variant_configs() -> None:
    base = config("rdhrl")
    expected = {
        "rdhrl-tre": {"ti_target": "2H"},
        "rdhrl-hp": {"use_high_policy": False},
        "rdhrl-te": {"ti_advantage": "value"},
        "rdhrl-cu": {"cross_trajectory": False},
        "rdhrl-ti": {"use_ti": False},
        "rdhgcbc": {
            "low_alpha": 0.0,
            "high_alpha": 0.0,
            "rep_dim": None,
            "train_value": False,
            "high_p_randomgoal": 0.0,
        },
    }
    for name, diff in expected.items():
        assert config(name) == dataclasses.replace(base, **diff), name
    for name in ("rdhrl-tre", "rdhrl-hp", "rdhrl-te", "rdhrl-cu", "rdhrl-ti"):  # each ablation: one field away
        cfg = config(name)
        assert sum(getattr(cfg, f.name) != getattr(base, f.name) for f in dataclasses.fields(base)) == 1, name
    cpu = config("rdhrl", "cpu")
    assert cpu.batch_size == 128 and cpu.value_hidden_dims == (256, 256) and cpu.te_hidden_dims == (256, 256)
    with pytest.raises(HarnessError):
        rdhrl.init(jax.random.PRNGKey(0), SPEC, config("rdhgcbc", ti_advantage="value"))


# ---------------------------------------------------------------- training under the engine


@pytest.mark.parametrize("name", VARIANTS)
def test_trains_under_the_trainer(name: str, smoke_data) -> None:
    ds, prep = smoke_data
    algo = get_algorithm(name)
    cfg = algo.config("smoke", {"batch_size": 16})
    trainer = Trainer(algo, cfg, device_tables(ds, dict(prep.tables)), chunk=2)
    spec = Spec(ds.obs_dim, ds.action_dim, prep.info)
    runs = []
    for seed in (0, 0, 1):
        state, key = init_state(algo, spec, cfg, seed)
        state, key, metrics = trainer.run(state, key, 0, 2)  # raises Diverged on NaN/Inf
        assert all(np.isfinite(v) for v in metrics.values())
        assert "te_loss" in metrics and ("ti_loss" in metrics) == cfg.use_ti
        runs.append(jax.tree.leaves(state.params))
    assert all(np.array_equal(a, b) for a, b in zip(runs[0], runs[1]))
    assert not all(np.array_equal(a, b) for a, b in zip(runs[0], runs[2]))


# ---------------------------------------------------------------- learning


# the real env on medium-maze tasks 1-6 BFS cells apart, 400 steps
MID_GOALS = FixedGoals(
    [((1, 1), (4, 4)), ((6, 6), (3, 3)), ((1, 6), (4, 5)), ((5, 3), (4, 2)), ((6, 1), (2, 4))], max_steps=400
)


LEARN_STEPS = 2000
LEARN_OVERRIDES = {"waysteps": 10, "n_clusters": 20}  # smoke nets; the maze is small, so are H and N


# slow (17-19 s each on 2 busy cores); by default: test_trains_under_the_trainer (every variant trains, seeded) and
# the hand-built sampling / acting tests above; no default test checks that RD-HRL's success rises.
@pytest.mark.slow
@pytest.mark.parametrize("data, margin", [("medium_navigate", 20.0), ("medium_stitch", 10.0)])
def test_rdhrl_learns_pointmaze(data: str, margin: float, request: pytest.FixtureRequest) -> None:
    """A short RD-HRL run on generated medium-maze data (navigate, and stitch: 50-step episodes that
    must be stitched) beats the untrained policy and a random-action control on the same real-env
    episodes (measured here: 0 -> 55-60 % and 0 -> 20-60 %; random actions 0 %)."""
    from harness.evaluate import Evaluator
    from harness.train import make_policy

    ds = request.getfixturevalue(data)
    algo = get_algorithm("rdhrl")
    cfg = algo.config("smoke", LEARN_OVERRIDES)
    prep = algo.prepare(ds, cfg)
    state, key = init_state(algo, Spec(ds.obs_dim, ds.action_dim, prep.info), cfg, 0)
    evaluate = Evaluator(MID_GOALS, "pointmaze-medium-navigate", episodes_per_task=4, cell_seed=0)
    random = evaluate(RandomActions(ds.action_dim)).score
    evaluate.count = 0  # the same episodes for each policy
    before = evaluate(make_policy(algo, state)).score
    trainer = Trainer(algo, cfg, device_tables(ds, dict(prep.tables)), chunk=LEARN_STEPS // 4)
    state, key, metrics = trainer.run(state, key, 0, LEARN_STEPS)
    evaluate.count = 0  # the same episodes as before training
    after = evaluate(make_policy(algo, state)).score
    print(f"rdhrl on {data}: {before:.0f}% -> {after:.0f}% after {LEARN_STEPS} steps; random actions {random:.0f}%")
    assert after >= random + margin, f"trained {after:.0f}% vs random actions {random:.0f}%"
    assert after >= before + margin, f"success {before:.0f}% -> {after:.0f}%"
    assert metrics["ti_beats_stay"] > 0.5  # g^TI is nearer the true target s_z than "stay at s" mostly
