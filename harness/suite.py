"""What a suite is: its tasks, how to get each task's dataset, how to evaluate on it, its profiles.

A suite is a plugin found through the entry-point group `harness.suites`. The engine only talks to
suites through this interface, so a new benchmark needs no change anywhere else.

`Suite` is what every suite has. The optional capabilities are protocols of their own, and the engine
asks `isinstance(suite, Capability)` whether a suite has one (they are runtime-checkable):

  ChoosesDefaultTasks  `default_tasks()`: the tasks a run without `--tasks` uses (else all of `tasks`)
  FetchesData          `fetch(task)`: `harness data fetch` downloads the task's data
  TrainsExperts        `experts`, `train_expert(...)`: `harness data expert NAME` retrains a data-collection
                       controller the suite generates its data with
  NamesDataSources     `data_source(task)`: where a task's data come from (`harness list tasks`)
  StandsInForPublished `published_task(task)`: the published task whose protocol a task's data made here
                       follow (antmaze's *-gen: D4RL's), so `--reference` sets that task's number beside it
  ReportsSubTasks      `sub_tasks(env)`: which of the goal's conditions hold (`harness rollouts` lists them)
  CapsEvalEnvs         `eval_env_cap`: a cell's evaluator holds at most this many envs at once (large envs)
  maze metadata        not a member: a suite whose tasks are mazes puts `harness.data.maze.Maze(...).as_meta()`
                       into each dataset's meta, and `harness.data.maze.maze_of(dataset.meta)` (None: no maze)
                       is how the engine asks (`harness data plot` and `harness rollouts` draw the walls)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from harness.data.dataset import GoalDataset

PROFILES = ("paper", "cpu", "smoke")


@dataclass(frozen=True)
class Profile:
    """Training/evaluation budget of one profile of one suite.

    `paper` reproduces the papers' settings (GPU/cluster scale); `cpu` is reduced so a real grid
    finishes on a laptop; `smoke` runs in seconds and is for tests only (its numbers mean nothing).
    """

    name: str
    train_steps: int
    eval_every: int
    eval_episodes: int  # per evaluation task
    task_budgets: dict[str, tuple[int, int]] = field(default_factory=dict)  # task -> (train_steps, eval_every)

    def steps_for(self, task: str) -> tuple[int, int]:
        """(training steps, evaluation interval) of `task`: its own budget where the profile sets one."""
        return self.task_budgets.get(task, (self.train_steps, self.eval_every))


@dataclass(frozen=True)
class EvalTask:
    """One fixed evaluation task (e.g. a start/goal pair); `options` are passed to the env's reset."""

    name: str
    options: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class EvalEnv(Protocol):
    """One evaluation environment, seen through the three calls the batched evaluator needs."""

    max_episode_steps: int

    def reset(self, task: EvalTask, seed: int) -> tuple[np.ndarray, np.ndarray]:
        """Start an episode of `task`; return (observation, goal observation fed to the agent)."""

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        """Apply an action; return (observation, progress in [0, 1], episode over?).

        progress is 1.0 on success for reaching tasks, or the fraction of subtasks done (kitchen).
        """


@runtime_checkable
class Suite(Protocol):
    name: str
    description: str
    tasks: tuple[str, ...]
    profiles: dict[str, Profile]

    def dataset(self, task: str, profile: str) -> GoalDataset:
        """Return the task's dataset: generate it, load the file the user placed, or raise
        DatasetError naming the expected file and the command that provides it."""

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        """The fixed evaluation tasks of `task`."""

    def make_env(self, task: str) -> EvalEnv:
        """A fresh evaluation env for `task`."""

    def score(self, progress: np.ndarray) -> float:
        """Normalise per-episode final progress into the suite's score (e.g. success rate x 100)."""

    def algo_overrides(self, task: str, algo: str) -> dict[str, Any]:
        """Per-task hyper-parameter overrides the papers use (e.g. HIQL waysteps 50 on ultra)."""


@runtime_checkable
class ChoosesDefaultTasks(Protocol):
    """A suite whose run without `--tasks` uses some of its tasks, e.g. antmaze: the D4RL tasks whose files
    are present, else the tasks it generates itself."""

    def default_tasks(self) -> tuple[tuple[str, ...], str]:
        """The tasks, and a line saying which and why (the run prints it first)."""


@runtime_checkable
class NamesDataSources(Protocol):
    """A suite whose tasks' data come from different places (antmaze: D4RL's files, data made here by D4RL's
    protocol, data made here by OGBench's), so that `harness list tasks` says which is which."""

    def data_source(self, task: str) -> str:
        """Where `task`'s data come from, in a few words."""


@runtime_checkable
class StandsInForPublished(Protocol):
    """A suite with tasks whose data are made here by a published task's protocol where the published file
    cannot be had (antmaze's *-gen: D4RL's antmaze-*-diverse/play), so that `harness report --reference`
    sets the published task's number beside such a row, and its caption says the data are not the file."""

    def published_task(self, task: str) -> str | None:
        """The published task `task`'s data stand in for; None for a task of its own."""


@runtime_checkable
class FetchesData(Protocol):
    """A suite that downloads its tasks' data where there is network (`harness data fetch TASK`)."""

    def fetch(self, task: str) -> Path:
        """Download `task`'s data (or find it in place); return where it is."""


@runtime_checkable
class ReportsSubTasks(Protocol):
    """A suite whose goals are several conditions at once (OGBench's manipulation: each cube, button, drawer,
    window), so that `harness rollouts` can say which of them an episode started and ended with met."""

    def sub_tasks(self, env: EvalEnv) -> dict[str, bool]:
        """Each condition of the env's current goal, by name, and whether the env's state meets it now."""


@runtime_checkable
class CapsEvalEnvs(Protocol):
    """A suite whose evaluation envs are large (OGBench's manipulation: their models' meshes and textures;
    reports/benchmarks.md measures them), so that a cell's evaluator holds at most `eval_env_cap` of them at
    once and runs an evaluation's episodes in waves, each in its row of the one-batch layout."""

    eval_env_cap: int


def eval_env_cap(suite: Suite) -> int | None:
    """The most evaluation envs a cell's evaluator may hold at once (None: one per episode)."""
    return suite.eval_env_cap if isinstance(suite, CapsEvalEnvs) else None


@runtime_checkable
class TrainsExperts(Protocol):
    """A suite that generates data with controllers it trains itself (`harness data expert NAME`)."""

    experts: tuple[str, ...]  # the names `harness data expert` accepts

    def train_expert(self, name: str, out: Path | None, seed: int, train_steps: int | None) -> str:
        """Retrain expert `name` (to `out`, default: where the suite reads it); a line saying what was written."""


def default_tasks(suite: Suite) -> tuple[tuple[str, ...], str | None]:
    """The tasks a run without `--tasks` uses, and a line saying why (None: all the suite's tasks)."""
    return suite.default_tasks() if isinstance(suite, ChoosesDefaultTasks) else (tuple(suite.tasks), None)


def paper_scale_profiles(cpu_eval_episodes: int = 10) -> dict[str, Profile]:
    """Budgets of the suites whose data come from the papers: `paper` = 1M updates, evaluated every
    100k with 50 episodes per task (HIQL / RD-HRL); `cpu` = 100k updates; `smoke` for tests."""
    return {
        "paper": Profile("paper", train_steps=1_000_000, eval_every=100_000, eval_episodes=50),
        "cpu": Profile("cpu", train_steps=100_000, eval_every=25_000, eval_episodes=cpu_eval_episodes),
        "smoke": Profile("smoke", train_steps=200, eval_every=100, eval_episodes=1),
    }


def default_score(progress: np.ndarray) -> float:
    """Success rate (or mean completed fraction) x 100."""
    return float(np.mean(progress) * 100.0)
