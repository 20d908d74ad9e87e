"""RD-HRL's training (algorithms/rdhrl/training.py): each loss reads the estimate its variant says, every
variant trains under the Trainer (seeded), and RD-HRL learns on the real env (slow)."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from algorithms import rdhrl
from harness.data.samplers import device_tables
from harness.plugin import Spec
from harness.registry import get_algorithm
from harness.train import Trainer, init_state
from tests.fixed_goals import FixedGoals, RandomActions
from tests.rdhrl_toys import config, loss, perturb, sample, toy_state

VARIANTS = ("rdhrl", "rdhrl-tre", "rdhrl-hp", "rdhrl-te", "rdhrl-cu", "rdhrl-ti", "rdhgcbc")


def test_advantage_sources(smoke_data) -> None:
    """rdhrl-te: the TI loss ignores TE (it reads V); rdhrl: it reads TE. rdhrl-ti: the pi^h loss reads TE."""
    ds, prep = smoke_data
    # the variants differ only in their losses, so one rdhrl batch serves all three
    batch = sample(jax.random.PRNGKey(4), device_tables(ds, dict(prep.tables)), config("rdhrl", batch_size=32))
    spec = Spec(ds.obs_dim, ds.action_dim, prep.info)  # TI classes = this prepare's regions
    for name, ti_reads_te in (("rdhrl", True), ("rdhrl-te", False)):
        state = rdhrl.init(jax.random.PRNGKey(0), spec, config(name))
        ti_loss = jax.jit(lambda p, b, state=state: rdhrl.ti_loss(p, state, b)[0])
        changed = abs(float(ti_loss(state.params, batch)) - float(ti_loss(perturb(state, "te").params, batch)))
        assert (changed > 1e-6) == ti_reads_te, name
    state = toy_state("rdhrl-ti")
    _, m = loss(state.params, state, batch)
    _, mp = loss(perturb(state, "te").params, state, batch)
    assert abs(float(m["high_actor_loss"]) - float(mp["high_actor_loss"])) > 1e-6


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
    before = evaluate(make_policy(algo, state)).score
    trainer = Trainer(algo, cfg, device_tables(ds, dict(prep.tables)), chunk=LEARN_STEPS // 4)
    state, key, metrics = trainer.run(state, key, 0, LEARN_STEPS)
    after = evaluate(make_policy(algo, state)).score
    print(f"rdhrl on {data}: {before:.0f}% -> {after:.0f}% after {LEARN_STEPS} steps; random actions {random:.0f}%")
    assert after >= random + margin, f"trained {after:.0f}% vs random actions {random:.0f}%"
    assert after >= before + margin, f"success {before:.0f}% -> {after:.0f}%"
    assert metrics["ti_beats_stay"] > 0.5  # g^TI is nearer the true target s_z than "stay at s" mostly
