"""Batched evaluation: all episodes of all evaluation tasks step in lockstep, one batched `act`
call per environment step (the policy sees a fixed-shape batch, so it compiles once)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import jax
import numpy as np

from harness.suite import EvalEnv, EvalTask, Suite

Recorder = Callable[[np.ndarray, dict[str, np.ndarray], np.ndarray], None]


class Policy(Protocol):
    """What `rollout` needs of a policy (harness.train.Policy is one)."""

    targets: dict[str, np.ndarray]

    def reset(self, obs: np.ndarray, goals: np.ndarray) -> None: ...

    def __call__(self, obs: np.ndarray, goals: np.ndarray, key: jax.Array) -> np.ndarray: ...


@dataclass(frozen=True)
class Evaluation:
    score: float
    per_task: dict[str, float]
    env_steps: int


def episode_seed(cell_seed: int, task_index: int, episode: int, evaluation: int) -> int:
    """Env seeds derived from the cell seed, so an evaluation is deterministic given the seed."""
    return (cell_seed * 1_000_003 + evaluation * 10_007 + task_index * 101 + episode) % (2**31 - 1)


def rollout(
    policy: Policy, envs: Sequence[EvalEnv], tasks: Sequence[EvalTask], seeds: Sequence[int], key: jax.Array,
    recorder: Recorder | None = None,
) -> tuple[np.ndarray, int]:
    """Run one episode in each env (env i on tasks[i] with seeds[i]) in lockstep; final progress.

    `recorder(obs, targets, done)`, if given, sees every step's observations (before acting), the
    policy's intermediate targets for them and which episodes were already over."""
    first = [env.reset(task, seed) for env, task, seed in zip(envs, tasks, seeds)]
    obs = np.stack([o for o, _ in first])
    goals = np.stack([g for _, g in first])
    progress = np.zeros(len(envs))
    done = np.zeros(len(envs), bool)
    steps = 0
    policy.reset(obs, goals)
    for _ in range(max(env.max_episode_steps for env in envs)):
        key, k_act = jax.random.split(key)
        actions = policy(obs, goals, k_act)
        if recorder is not None:
            recorder(obs.copy(), policy.targets, done.copy())
        for i in np.flatnonzero(~done):
            obs[i], progress[i], done[i] = envs[i].step(actions[i])
            steps += 1
        if done.all():
            break
    return progress, steps


class Evaluator:
    """Evaluates policies on one task of a suite, keeping its environments between evaluations."""

    def __init__(self, suite: Suite, task: str, episodes_per_task: int, cell_seed: int) -> None:
        self.suite, self.task, self.cell_seed = suite, task, cell_seed
        self.eval_tasks = suite.eval_tasks(task)
        self.plan = [(i, t, e) for i, t in enumerate(self.eval_tasks) for e in range(episodes_per_task)]
        self.envs = [suite.make_env(task) for _ in self.plan]
        self.count = 0

    def __call__(self, policy: Policy) -> Evaluation:
        seeds = [episode_seed(self.cell_seed, i, e, self.count) for i, _, e in self.plan]
        key = jax.random.PRNGKey(episode_seed(self.cell_seed, 0, 0, self.count))
        progress, steps = rollout(policy, self.envs, [t for _, t, _ in self.plan], seeds, key)
        self.count += 1
        index = np.array([i for i, _, _ in self.plan])
        per_task = {t.name: self.suite.score(progress[index == i]) for i, t in enumerate(self.eval_tasks)}
        return Evaluation(self.suite.score(progress), per_task, steps)
