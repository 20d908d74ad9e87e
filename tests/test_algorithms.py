"""The baselines learn, the engine is deterministic, fused updates equal single ones, NaNs are caught."""

from __future__ import annotations

import dataclasses

import jax
import numpy as np
import pytest

from harness.data.samplers import device_tables
from harness.evaluate import Evaluator
from harness.plugin import Spec
from harness.registry import algorithms, get_algorithm
from harness.train import Diverged, Trainer, init_state, make_policy
from tests.fixed_goals import FixedGoals, RandomActions

BASELINES = ["gcbc", "gciql", "hiql", "hgcbc"]
LEARNING_STEPS = 3000


# goals 2 cells away, 150 steps
NEAR_GOALS = FixedGoals([((1, 1), (2, 2)), ((4, 4), (3, 3)), ((2, 5), (1, 6))], max_steps=150)


def _imitation_loss(metrics: dict[str, float]) -> float:
    """The policy's unweighted imitation error (AWR-weighted losses rise as advantages sharpen)."""
    return next(v for k, v in sorted(metrics.items()) if "mse" in k or k == "bc_loss")


def _learning_config(algo):  # noqa: ANN001, ANN202
    return dataclasses.replace(
        algo.config("smoke"), **({"waysteps": 10} if hasattr(algo.config("smoke"), "waysteps") else {})
    )


# slow (7-35 s each on 2 busy cores); by default only the mechanics: each baseline trains (the seed tests below),
# fused = single, vmap = alone, test_target_value.py, the smoke grid, test_plugin_contract.py. No default test
# checks that success rises or the loss falls.
@pytest.mark.slow
@pytest.mark.parametrize("name", BASELINES + (["torch-gcbc"] if "torch-gcbc" in algorithms() else []))
def test_baseline_learns_a_generated_task(name: str, medium_navigate) -> None:  # noqa: ANN001
    """3000 smoke updates on generated medium-maze data beat, on the same 12 real-env episodes, both the
    untrained policy and a random-action control by 25 points (3 episodes; measured: random actions 0 %,
    untrained 0-33 %, trained 33-100 %)."""
    algo = get_algorithm(name)
    config = _learning_config(algo)
    tables = device_tables(medium_navigate)
    state, key = init_state(algo, Spec(medium_navigate.obs_dim, 2), config, seed=0)
    evaluate = Evaluator(NEAR_GOALS, "pointmaze-medium-navigate", episodes_per_task=4, cell_seed=0)
    random = evaluate(RandomActions(2)).score
    before = evaluate(make_policy(algo, state)).score
    trainer = Trainer(algo, config, tables, chunk=LEARNING_STEPS // 10 if algo.jax else 1)
    losses = []
    for step in range(0, LEARNING_STEPS, LEARNING_STEPS // 10 if algo.jax else 300):
        state, key, metrics = trainer.run(state, key, step, LEARNING_STEPS // 10 if algo.jax else 300)
        losses.append(_imitation_loss(metrics))
    after = evaluate(make_policy(algo, state)).score
    print(f"{name}: untrained {before:.0f}%, random actions {random:.0f}%, trained {after:.0f}%")
    assert after >= random + 25.0, f"{name}: trained {after:.0f}% vs random actions {random:.0f}%"
    assert after >= before + 25.0, f"{name}: success {before:.0f}% -> {after:.0f}%"
    assert np.mean(losses[-3:]) < losses[0], f"{name}: actor loss did not go down: {losses}"


def _params(state):  # noqa: ANN001, ANN202
    return jax.tree.leaves(jax.device_get(state.params))


@pytest.mark.parametrize("name", BASELINES)
def test_same_seed_same_parameters_different_seed_different(name: str, medium_navigate) -> None:  # noqa: ANN001
    algo = get_algorithm(name)
    config = algo.config("smoke")
    tables = device_tables(medium_navigate)
    spec = Spec(medium_navigate.obs_dim, 2)

    def train(seed: int):  # noqa: ANN202
        state, key = init_state(algo, spec, config, seed)
        return Trainer(algo, config, tables, chunk=50).run(state, key, 0, 100)[0]

    a, b, c = train(0), train(0), train(1)
    for x, y in zip(_params(a), _params(b)):
        np.testing.assert_array_equal(x, y)
    assert any(not np.array_equal(x, z) for x, z in zip(_params(a), _params(c)))


def test_fused_updates_equal_single_updates(medium_navigate) -> None:  # noqa: ANN001
    algo = get_algorithm("hiql")
    config = algo.config("smoke")
    tables = device_tables(medium_navigate)
    spec = Spec(medium_navigate.obs_dim, 2)
    fused = Trainer(algo, config, tables, chunk=20).run(*init_state(algo, spec, config, 0), 0, 20)[0]
    single = Trainer(algo, config, tables, chunk=1).run(*init_state(algo, spec, config, 0), 0, 20)[0]
    for x, y in zip(_params(fused), _params(single)):
        np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-6)


def test_vmap_over_seeds_matches_separate_runs(medium_navigate) -> None:  # noqa: ANN001
    algo = get_algorithm("gcbc")
    config = algo.config("smoke")
    tables = device_tables(medium_navigate)
    spec = Spec(medium_navigate.obs_dim, 2)
    stacked = Trainer(algo, config, tables, chunk=10, vmap_seeds=True).run(
        *init_state(algo, spec, config, [0, 1]), 0, 10
    )[0]
    alone = Trainer(algo, config, tables, chunk=10).run(*init_state(algo, spec, config, 1), 0, 10)[0]
    for x, y in zip(_params(stacked), _params(alone)):
        np.testing.assert_allclose(x[1], y, rtol=1e-5, atol=1e-6)


def test_diverging_config_reports_step_and_metric(medium_navigate) -> None:  # noqa: ANN001
    algo = get_algorithm("gcbc")
    config = dataclasses.replace(algo.config("smoke"), lr=1e6)
    trainer = Trainer(algo, config, device_tables(medium_navigate), chunk=50)
    with pytest.raises(Diverged) as err:
        trainer.run(*init_state(algo, Spec(2, 2), config, 0), 0, 200)
    assert 1 <= err.value.step <= 200, err.value.step  # within the 200 updates run, whichever metric it names
    assert err.value.metric in ("actor_loss", "bc_mse"), err.value.metric  # GCBC's metrics
    assert f"at step {err.value.step}" in str(err.value)
    # and it is the first diverging update: one update fewer, taken one at a time, trains without divergence
    step, fresh = err.value.step, Trainer(algo, config, device_tables(medium_navigate), chunk=1)
    if step > 1:
        fresh.run(*init_state(algo, Spec(2, 2), config, 0), 0, step - 1)
    with pytest.raises(Diverged) as again:
        fresh.run(*init_state(algo, Spec(2, 2), config, 0), 0, step)
    assert again.value.step == step
