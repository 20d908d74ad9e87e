"""RD-HRL family (algorithms/rdhrl.py): TE/TI sampling checked by hand (Eq. 8-10), each variant
changes exactly its piece, every variant trains under the Trainer, and RD-HRL learns on the real env."""

from __future__ import annotations

import dataclasses
import functools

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
from tests.fixed_goals import FixedGoals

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


def toy_tables() -> dict:
    obs = np.stack([np.arange(16, dtype=np.float32), np.zeros(16, np.float32)], axis=1)
    ds = GoalDataset(obs, np.zeros((16, 2), np.float32), obs + 0.5, TOY_ENDS)
    tables, _ = rdhrl.tre_tables(TOY_LABELS, TOY_ENDS, 6, 2)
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
    tables, info = rdhrl.tre_tables(TOY_LABELS, TOY_ENDS, 6, 2)
    assert info["regions"] == [0, 1, 2] and info["n_regions"] == 3
    assert tables["next_entry_index"].tolist() == TOY_NEXT_ENTRY
    assert sorted(tables["te_start_index"].tolist()) == sorted(TOY_TE)
    ptr, idx = tables["region_entry_ptr"], tables["region_entry_idx"]
    assert [idx[ptr[r]:ptr[r + 1]].tolist() for r in range(3)] == [[0, 15], [3, 8], [5, 13]]


def test_tre_errors_are_one_line() -> None:
    with pytest.raises(HarnessError, match="no transition region"):
        rdhrl.tre_tables(TOY_LABELS, TOY_ENDS, 6, 4)
    labels = np.array([0, 1, 2, 2, 0, 3, 2, 2, 1])  # Z = {2} (futures {2, 0, 1}), entered once per episode
    ends = np.zeros(9, dtype=bool)
    ends[[4, 8]] = True
    with pytest.raises(HarnessError, match="no trajectory enters two") as exc:
        rdhrl.tre_tables(labels, ends, 4, 3)
    assert "\n" not in str(exc.value)


def test_prepare_on_real_data(smoke_data) -> None:
    ds, prep = smoke_data
    assert prep.info["n_clusters"] == 60 and 0 < prep.info["n_regions"] <= 60
    for key in ("labels", "next_entry_index", "has_next_entry"):
        assert prep.tables[key].shape == (ds.size,)
    assert prep.tables["region_entry_ptr"].shape == (61,)
    with pytest.raises(HarnessError, match="min_future_clusters"):  # what prepare raises on the same labels
        rdhrl.tre_tables(prep.tables["labels"], ds.episode_ends, 60, 1000)


def test_prepare_chooses_n_automatically(smoke_data) -> None:
    ds, _ = smoke_data
    small = GoalDataset(ds.observations[:1000], ds.actions[:1000], ds.next_observations[:1000],
                        np.concatenate([ds.episode_ends[:999], [True]]), ds.goal_dims)
    prep = rdhrl.prepare(small, config("rdhrl", n_clusters=None, n_clusters_candidates=(4, 8, 12, 16),
                                       min_future_clusters=2))
    assert prep.info["n_clusters"] == 12  # App. C rule: the only third difference belongs to N_2
    assert len(prep.info["wcss"]) == 4 and prep.info["n_clusters_candidates"] == [4, 8, 12, 16]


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
    np.testing.assert_allclose(cfg.discount * b["te_masks"],
                               cfg.discount ** b["te_distance"] * (1 - reached), rtol=1e-5)
    # te_reward="negative": -1 per step until the goal (k = g - t1) or over the whole macro-step (k = d)
    k = np.where(reached > 0, g - t1, b["te_distance"])
    np.testing.assert_allclose(b["te_rewards"], -(1 - cfg.discount**k) / (1 - cfg.discount), rtol=1e-5)
    paper = jax.tree.map(np.asarray, sample(jax.random.PRNGKey(0), toy_tables(), config("rdhrl", batch_size=2048,
                                                                                           te_reward="paper")))
    np.testing.assert_array_equal(paper["te_rewards"], paper["te_reached"])  # Eq. 9 literally
    cross = EPISODE[t2] != EPISODE[t1]
    np.testing.assert_array_equal(b["te_cross"], cross.astype(np.float32))
    assert 0.3 < cross.mean() < 0.7  # 2 entries per region, one on another trajectory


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


@pytest.mark.parametrize("name", ["rdhrl", "rdhrl-tre"])
def test_ti_targets(name: str) -> None:
    cfg = config(name, batch_size=512, waysteps=2)
    b = jax.tree.map(np.asarray, sample(jax.random.PRNGKey(2), toy_tables(), cfg))
    idx = b["indices"]
    end = np.array([6] * 7 + [11] * 5 + [15] * 4)[idx]
    z = np.array(TOY_NEXT_ENTRY)[idx] if name == "rdhrl" else np.minimum(idx + 4, end)
    np.testing.assert_array_equal(b["ti_target_index"], z)
    np.testing.assert_array_equal(b["ti_targets"][:, 0], z)
    np.testing.assert_array_equal(b["ti_distance"], z - idx)
    np.testing.assert_array_equal(b["subgoal_targets"][:, 0], np.minimum(idx + 2, z))


# ---------------------------------------------------------------- each variant changes its piece


@functools.cache
def _cached_state(name: str, overrides: tuple) -> object:
    return rdhrl.init(jax.random.PRNGKey(0), Spec(2, 2), config(name, **dict(overrides)))


def _state(name: str, **overrides) -> object:
    """An untrained smoke state; direct_goal_steps=0 (pure Eq. 7) unless overridden."""
    return _cached_state(name, tuple(sorted({"direct_goal_steps": 0, **overrides}.items())))


def _perturb(state, module: str):
    params = dict(state.params)
    params[module] = jax.tree.map(lambda x: x + 0.5 * jnp.sign(jnp.sin(jnp.arange(x.size) + 1.0)).reshape(x.shape),
                                  params[module])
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
    state = _state("rdhrl")
    nets = rdhrl.state_networks(state)
    g_ti = nets.ti.apply(state.params["ti"], OBS, GOALS)
    np.testing.assert_allclose(act(state, OBS, GOALS, KEY, 0.0),
                               act_towards(state, OBS, g_ti, jax.random.split(KEY)[1], 0.0), atol=1e-6)
    # the task goal replaces g^TI where V says it is within direct_goal_steps (untrained V ~ 0: 0 steps)
    near = _state("rdhrl", direct_goal_steps=100)
    target = jax.jit(rdhrl.decision_target)
    np.testing.assert_array_equal(target(near, OBS, GOALS, KEY, 0.0), GOALS)
    params = jax.tree.map(lambda x: x, near.params)  # V ~ -1000: far beyond 100 steps, so g^TI is kept
    params["value"]["params"]["heads"]["Dense_2"]["bias"] = jnp.full((2, 1), -1000.0)
    np.testing.assert_allclose(target(near.replace(params=params), OBS, GOALS, KEY, 0.0), g_ti, atol=1e-6)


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
    for name, ti_reads_te in (("rdhrl", True), ("rdhrl-te", False)):
        state = _state(name)
        nets, cfg = rdhrl.state_networks(state), state.config
        ti_loss = jax.jit(lambda p, b, nets=nets, cfg=cfg: rdhrl.ti_loss(p, nets, b, cfg)[0])
        changed = abs(float(ti_loss(state.params, batch)) - float(ti_loss(_perturb(state, "te").params, batch)))
        assert (changed > 1e-6) == ti_reads_te, name
    state = _state("rdhrl-ti")
    _, m = loss(state.params, state, batch)
    _, mp = loss(_perturb(state, "te").params, state, batch)
    assert abs(float(m["high_actor_loss"]) - float(mp["high_actor_loss"])) > 1e-6


def test_variant_configs() -> None:
    base = config("rdhrl")
    expected = {"rdhrl-tre": {"ti_target": "2H"}, "rdhrl-hp": {"use_high_policy": False},
                "rdhrl-te": {"ti_advantage": "value"}, "rdhrl-cu": {"cross_trajectory": False},
                "rdhrl-ti": {"use_ti": False},
                "rdhgcbc": {"low_alpha": 0.0, "high_alpha": 0.0, "rep_dim": None, "train_value": False,
                            "high_p_randomgoal": 0.0}}
    for name, diff in expected.items():
        assert config(name) == dataclasses.replace(base, **diff), name
    cpu = config("rdhrl", "cpu")
    assert cpu.batch_size == 128 and cpu.value_hidden_dims == (256, 256) and cpu.te_hidden_dims == (256, 256)
    with pytest.raises(HarnessError):
        rdhrl.init(jax.random.PRNGKey(0), Spec(2, 2), config("rdhgcbc", ti_advantage="value"))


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
MID_GOALS = FixedGoals([((1, 1), (4, 4)), ((6, 6), (3, 3)), ((1, 6), (4, 5)), ((5, 3), (4, 2)), ((6, 1), (2, 4))],
                       max_steps=400)


LEARN_STEPS = 2000
LEARN_OVERRIDES = {"waysteps": 10, "n_clusters": 20}  # smoke nets; the maze is small, so are H and N


@pytest.mark.parametrize("data, margin", [("medium_navigate", 20.0), ("medium_stitch", 10.0)])
def test_rdhrl_learns_pointmaze(data: str, margin: float, request: pytest.FixtureRequest) -> None:
    """A short RD-HRL run on generated medium-maze data (navigate, and stitch: 50-step episodes that
    must be stitched) beats the untrained policy on the real env (measured here: 0 -> 55 % and
    0 -> 20 %)."""
    from harness.evaluate import Evaluator
    from harness.train import make_policy

    ds = request.getfixturevalue(data)
    algo = get_algorithm("rdhrl")
    cfg = algo.config("smoke", LEARN_OVERRIDES)
    prep = algo.prepare(ds, cfg)
    state, key = init_state(algo, Spec(ds.obs_dim, ds.action_dim, prep.info), cfg, 0)
    evaluate = Evaluator(MID_GOALS, "pointmaze-medium-navigate", episodes_per_task=4, cell_seed=0)
    before = evaluate(make_policy(algo, state)).score
    trainer = Trainer(algo, cfg, device_tables(ds, dict(prep.tables)), chunk=LEARN_STEPS // 4)
    state, key, metrics = trainer.run(state, key, 0, LEARN_STEPS)
    evaluate.count = 0  # the same episodes as before training
    after = evaluate(make_policy(algo, state)).score
    print(f"rdhrl on {data} (mid-range goals): {before:.0f}% -> {after:.0f}% after {LEARN_STEPS} steps")
    assert after >= before + margin, f"success {before:.0f}% -> {after:.0f}%"
    assert metrics["ti_mse"] < 5.0  # TI predicts the next region entry (obs are xy, cells 4 units wide)
