"""Batched evaluation: all episodes of all evaluation tasks step in lockstep, one batched `act`
call per environment step (the policy sees a fixed-shape batch, so it compiles once). A seed
group's episodes (K seeds x the episodes of one) step in the same lockstep batch."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import jax
import jax.numpy as jnp
import numpy as np

from harness.suite import EvalEnv, EvalTask, Suite, eval_env_cap

Recorder = Callable[[np.ndarray, dict[str, np.ndarray], np.ndarray], None]


class Policy(Protocol):
    """What `rollout_steps` needs of a policy (harness.train.Policy is one). `seeds` is None for one
    seed's policy, K for a seed group's, which then takes one key per seed."""

    targets: dict[str, np.ndarray]
    seeds: int | None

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


def split_keys(key: jax.Array) -> tuple[jax.Array, jax.Array]:
    """`jax.random.split` of a key, or of each of a stack of per-seed keys (the chain each seed
    would follow alone)."""
    if key.ndim == 1:
        new, sub = jax.random.split(key)
        return new, sub
    pairs = jax.vmap(jax.random.split)(key)
    return pairs[:, 0], pairs[:, 1]


def rollout_steps(
    policy: Policy,
    envs: Sequence[EvalEnv],
    tasks: Sequence[EvalTask],
    seeds: Sequence[int],
    key: jax.Array,
    recorder: Recorder | None = None,
    rows: Sequence[int] | None = None,
    width: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Run one episode in each env (env i on tasks[i] with seeds[i]) in lockstep; each episode's final progress
    and env steps. `key` is a key, or one key per seed for a seed group's policy.

    `recorder(obs, targets, done)`, if given, sees every step's observations (before acting), the policy's
    intermediate targets for them and which episodes were already over.

    `rows`, `width`: the episodes take these rows of a `width`-row batch (default: rows 0..n-1 of n); the
    other rows start as the first episode does, are over from the start and never step. A policy acts row
    by row, and its compiled kernels round by row and batch shape only (not by what the other rows hold),
    so an episode at row r of a width-row batch acts as it does at row r of any batch of that width."""
    rows = np.arange(len(envs)) if rows is None else np.asarray(rows)
    width = len(envs) if width is None else width
    first = [env.reset(task, seed) for env, task, seed in zip(envs, tasks, seeds)]
    obs = np.repeat(first[0][0][None], width, axis=0)
    goals = np.repeat(first[0][1][None], width, axis=0)
    obs[rows], goals[rows] = np.stack([o for o, _ in first]), np.stack([g for _, g in first])
    env_at = dict(zip(rows.tolist(), envs))
    progress = np.zeros(width)
    done = np.ones(width, bool)
    done[rows] = False
    steps = np.zeros(width, int)
    policy.reset(obs, goals)
    for _ in range(max(env.max_episode_steps for env in envs)):
        key, k_act = split_keys(key)
        actions = policy(obs, goals, k_act)
        if recorder is not None:
            recorder(obs.copy(), policy.targets, done.copy())
        for i in np.flatnonzero(~done):
            obs[i], progress[i], done[i] = env_at[i].step(actions[i])
            steps[i] += 1
        if done.all():
            break
    return progress[rows], steps[rows]


def episode_plan(n_tasks: int, episodes_per_task: int) -> list[tuple[int, int]]:
    """(task index, episode) of each row of one seed's evaluation batch, in row order: task-major."""
    return [(i, e) for i in range(n_tasks) for e in range(episodes_per_task)]


def wave_size(episodes: int, seeds: int, cap: int | None) -> int:
    """Episodes per seed in one lockstep wave: all of them, or as many as `cap` envs hold for `seeds` seeds
    (at least one)."""
    return episodes if cap is None else max(1, min(episodes, cap // seeds))


class Evaluator:
    """Evaluates policies on one task of a suite, keeping its environments between evaluations.

    `cell_seed` is one seed, or the seeds of a seed group: each seed has its own environments and
    is evaluated on the env seeds and keys it would get alone, all seeds in one lockstep batch.

    A suite that caps its envs (`CapsEvalEnvs`) gets `wave_size(...)` envs per seed: the episodes of an
    evaluation then run in consecutive waves of that many per seed, each on its own env seed and in its
    row of a full-width batch, so the results are those of one batch."""

    def __init__(self, suite: Suite, task: str, episodes_per_task: int, cell_seed: int | Sequence[int]) -> None:
        self.suite, self.task = suite, task
        self.cell_seeds = [cell_seed] if isinstance(cell_seed, int) else list(cell_seed)
        self.eval_tasks = suite.eval_tasks(task)
        self.plan = [(i, self.eval_tasks[i], e) for i, e in episode_plan(len(self.eval_tasks), episodes_per_task)]
        self.wave = wave_size(len(self.plan), len(self.cell_seeds), eval_env_cap(suite))
        self.envs = {s: [suite.make_env(task) for _ in range(self.wave)] for s in self.cell_seeds}

    def __call__(self, policy: Policy, evaluation: int = 0) -> Evaluation:
        """Evaluate one seed's policy (the evaluator's only seed)."""
        (result,) = self.evaluate(policy, self.cell_seeds, evaluation)
        return result

    def env_seeds(self, seeds: Sequence[int], evaluation: int) -> list[int]:
        """The env seed of every episode of evaluation number `evaluation` of `seeds`, in plan order per seed."""
        return [episode_seed(s, i, e, evaluation) for s in seeds for i, _, e in self.plan]

    def episodes(self, policy: Policy, seeds: Sequence[int], evaluation: int) -> tuple[np.ndarray, np.ndarray]:
        """Evaluation number `evaluation` of `seeds` (a cell's index-th evaluation: its env seeds and keys are
        that evaluation's whatever ran before, so a resumed cell gets the episodes it would have got running
        through): each episode's final progress and env steps, as `env_seeds` orders them.

        Each episode keeps the row of the one-batch layout (seed-major, plan order) whatever its wave, so
        waves give the results of one batch."""
        keys = jnp.stack([jax.random.PRNGKey(episode_seed(s, 0, 0, evaluation)) for s in seeds])
        env_seeds = np.array(self.env_seeds(seeds, evaluation)).reshape(len(seeds), -1)
        layout = np.arange(env_seeds.size).reshape(env_seeds.shape)
        progress, steps = np.zeros(env_seeds.shape), np.zeros(env_seeds.shape, int)
        for start in range(0, len(self.plan), self.wave):
            part = slice(start, start + self.wave)
            plan = self.plan[part]
            p, n = rollout_steps(
                policy,
                [env for s in seeds for env in self.envs[s][: len(plan)]],
                [t for _, t, _ in plan] * len(seeds),
                [int(x) for x in env_seeds[:, part].ravel()],
                keys if policy.seeds is not None else keys[0],
                rows=layout[:, part].ravel(),
                width=layout.size,
            )
            progress[:, part], steps[:, part] = p.reshape(len(seeds), -1), n.reshape(len(seeds), -1)
        return progress.ravel(), steps.ravel()

    def evaluate(self, policy: Policy, seeds: Sequence[int], evaluation: int) -> list[Evaluation]:
        """Evaluation number `evaluation` (`episodes`) of `seeds` (some of the evaluator's; a group policy's
        seeds, in its order) at once."""
        progress, steps = self.episodes(policy, seeds, evaluation)
        blocks = zip(progress.reshape(len(seeds), -1), steps.reshape(len(seeds), -1))
        return [self._evaluation(p, int(n.sum())) for p, n in blocks]

    def _evaluation(self, progress: np.ndarray, env_steps: int) -> Evaluation:
        index = np.array([i for i, _, _ in self.plan])
        per_task = {t.name: self.suite.score(progress[index == i]) for i, t in enumerate(self.eval_tasks)}
        return Evaluation(self.suite.score(progress), per_task, env_steps)
