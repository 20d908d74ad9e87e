"""A view of the pointmaze suite with hand-picked (start cell, goal cell) evaluation tasks, for tests
that need goals a short training run can reach. Envs are the suite's real MuJoCo envs. `RandomActions`: the
learning tests' random-action control."""

from __future__ import annotations

import numpy as np

from harness.suite import EvalTask
from suites.pointmaze import SUITE


class FixedGoals:
    def __init__(self, pairs: list[tuple[tuple[int, int], tuple[int, int]]], max_steps: int) -> None:
        self.pairs, self.max_steps = pairs, max_steps

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        return tuple(
            EvalTask(f"pair{i}", {"task_info": {"init_ij": a, "goal_ij": b}}) for i, (a, b) in enumerate(self.pairs)
        )

    def make_env(self, task: str):  # noqa: ANN201
        env = SUITE.make_env(task)
        env.max_episode_steps = self.max_steps
        return env

    def score(self, progress: np.ndarray) -> float:
        return SUITE.score(progress)


class RandomActions:
    """The learning tests' control: uniform random actions in the action box [-1, 1], drawn from the
    evaluator's keys (a trained policy must beat moving at random, not only the untrained one, which
    mostly stands still)."""

    seeds = None

    def __init__(self, action_dim: int) -> None:
        self.action_dim = action_dim
        self.targets: dict[str, np.ndarray] = {}

    def reset(self, obs: np.ndarray, goals: np.ndarray) -> None:
        pass

    def __call__(self, obs: np.ndarray, goals: np.ndarray, key) -> np.ndarray:  # noqa: ANN001
        import jax

        return np.asarray(jax.random.uniform(key, (len(obs), self.action_dim), minval=-1.0, maxval=1.0))
