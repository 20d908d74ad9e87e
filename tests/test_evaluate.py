"""The batched evaluator: a suite that caps its envs (`CapsEvalEnvs`) gets the results of one lockstep batch
from waves of few envs."""

from __future__ import annotations

import numpy as np
import pytest

from harness.evaluate import Evaluator, wave_size
from harness.suite import EvalTask


class _Walk:
    """A 1-d walk from a start the env seed sets; the episode succeeds once the position passes 1."""

    max_episode_steps = 40

    def __init__(self) -> None:
        self.x, self.t = 0.0, 0

    def reset(self, task: EvalTask, seed: int) -> tuple[np.ndarray, np.ndarray]:
        self.x, self.t = task.options["start"] - (seed % 7) * 0.05, 0
        return np.array([self.x], np.float32), np.ones(1, np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        self.x, self.t = self.x + float(action[0]), self.t + 1
        success = self.x > 1.0
        return np.array([self.x], np.float32), float(success), success or self.t >= self.max_episode_steps


class _WalkSuite:
    def __init__(self, cap: int | None) -> None:
        self.made = 0
        if cap is not None:
            self.eval_env_cap = cap

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        return (EvalTask("near", {"start": 0.5}), EvalTask("far", {"start": 0.0}))

    def make_env(self, task: str) -> _Walk:
        self.made += 1
        return _Walk()

    def score(self, progress: np.ndarray) -> float:
        return float(np.mean(progress) * 100)


class _ShapeDependentPolicy:
    """Acts like a compiled policy whose rounding depends on an episode's row and the batch's shape (XLA's CPU
    kernels do, by ulps; here by a visible step), and never on the other rows."""

    targets: dict[str, np.ndarray] = {}
    seeds = None

    def reset(self, obs: np.ndarray, goals: np.ndarray) -> None:
        pass

    def __call__(self, obs: np.ndarray, goals: np.ndarray, key: object) -> np.ndarray:
        rows = np.arange(len(obs))[:, None]
        return 0.02 + 0.002 * rows + 0.0005 * len(obs) + 0.0 * obs


@pytest.mark.parametrize("seeds, cap", [(0, 3), ([3, 4], 4), ([3, 4], 1)])
def test_capped_evaluator_holds_few_envs_and_gives_the_one_batch_results(seeds: int | list[int], cap: int) -> None:
    one_batch, capped = _WalkSuite(None), _WalkSuite(cap)
    group = [seeds] if isinstance(seeds, int) else seeds
    results = []
    for suite in (one_batch, capped):
        evaluator = Evaluator(suite, "walk", 4, seeds)  # 2 tasks x 4 episodes per seed
        results.append([evaluator.episodes(_ShapeDependentPolicy(), group, e) for e in range(2)])
    assert one_batch.made == 8 * len(group)
    assert capped.made == len(group) * max(1, cap // len(group)) <= max(cap, len(group))
    for (p_one, n_one), (p_cap, n_cap) in zip(*results):
        assert len(set(n_one.tolist())) > 3  # the episodes' lengths differ by row, so a moved episode would show
        np.testing.assert_array_equal(p_cap, p_one)
        np.testing.assert_array_equal(n_cap, n_one)


def test_wave_size() -> None:
    assert wave_size(50, 1, None) == 50
    assert wave_size(50, 1, 25) == 25
    assert wave_size(50, 4, 25) == 6
    assert wave_size(50, 50, 25) == 1  # a wave holds one episode of each seed at least
    assert wave_size(10, 1, 25) == 10


@pytest.mark.parametrize(("episodes", "cap"), [(3, None), (8, None), (8, 3)])
def test_a_replay_is_the_evaluations_own_episodes(
    episodes: int, cap: int | None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """`harness rollouts` replays each episode in the row the evaluation ran it in, so its outcome is the
    evaluation's, however many episodes are replayed; a capped suite's replay holds at most its cap of envs."""
    from types import SimpleNamespace

    from harness import rollouts
    from harness.cell import Budget
    from harness.results import Cell

    suite = _WalkSuite(cap)
    monkeypatch.setattr(rollouts, "get_suite", lambda name: suite)
    monkeypatch.setattr(rollouts, "get_algorithm", lambda name: None)
    monkeypatch.setattr(rollouts, "make_policy", lambda algo, state: _ShapeDependentPolicy())
    budget = Budget(train_steps=200, eval_every=100, eval_episodes=4)
    evaluator = Evaluator(suite, "walk", budget.eval_episodes, 5)
    progress, steps = evaluator.episodes(_ShapeDependentPolicy(), [5], 1)  # the evaluation at step 200
    dataset = SimpleNamespace(meta={}, goal_index=np.array([0]))
    suite.made = 0
    replayed = rollouts.record_episodes(Cell("walk", "walk", "any", 5, "smoke"), budget, None, 200, episodes, dataset)
    assert suite.made == (episodes if cap is None else cap)
    index = [(k % 2) * budget.eval_episodes + k // 2 for k in range(episodes)]  # round-robin over the 2 tasks
    assert [ep.success_step for ep in replayed] == rollouts.success_steps(progress[index], steps[index])
    assert len({ep.success_step for ep in replayed}) > 2
