"""OGBench suite: the 47 state-based OGBench datasets, loaded from their published .npz files.

Data: `<name>.npz` from OGBENCH_DATA_DIR (default ~/.ogbench/data, OGBench's own default), read with
`load_ogbench_npz`; `harness data fetch <name>` downloads it (and its `-val` file) with
`ogbench.download_datasets`. Evaluation: the env `ogbench.make_env_and_datasets(name, env_only=True)`
makes (its own time limit), the 5 evaluation tasks of that env via
`reset(options=dict(task_id=i))` (i = 1..5), the goal fed to the agent is `info['goal']` (a full goal
observation), success = `info['success']`, score = success rate x 100.

Not listed: the 35 pixel-based `visual-*` datasets (the algorithms here are MLPs) and the 3
`powderworld-*` ones (discrete actions, image observations).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from harness.data.dataset import GoalDataset
from harness.errors import DatasetError, HarnessError
from harness.suite import EvalTask, Profile, default_score, paper_scale_profiles

_LOCOMOTION = (
    [f"pointmaze-{m}-{k}-v0" for m in ("medium", "large", "giant", "teleport") for k in ("navigate", "stitch")]
    + [f"antmaze-{m}-{k}-v0" for m in ("medium", "large", "giant", "teleport") for k in ("navigate", "stitch")]
    + [f"antmaze-{m}-explore-v0" for m in ("medium", "large", "teleport")]
    + [f"humanoidmaze-{m}-{k}-v0" for m in ("medium", "large", "giant") for k in ("navigate", "stitch")]
    + [f"antsoccer-{m}-{k}-v0" for m in ("arena", "medium") for k in ("navigate", "stitch")]
)
_MANIPULATION = (
    [f"cube-{n}-{k}-v0" for n in ("single", "double", "triple", "quadruple") for k in ("play", "noisy")]
    + [f"scene-{k}-v0" for k in ("play", "noisy")]
    + [f"puzzle-{n}-{k}-v0" for n in ("3x3", "4x4", "4x5", "4x6") for k in ("play", "noisy")]
)
TASKS: tuple[str, ...] = tuple(_LOCOMOTION + _MANIPULATION)
NUM_EVAL_TASKS = 5
DATASET_URL = "https://rail.eecs.berkeley.edu/datasets/ogbench"


def env_name(task: str) -> str:
    """The env id of a dataset name: the dataset type (navigate, stitch, play, ...) removed, as OGBench does."""
    splits = task.split("-")
    return "-".join(splits[:-2] + splits[-1:])


def _check_task(task: str) -> None:
    if task not in TASKS:
        raise HarnessError(f"unknown task {task!r}; valid choices: {', '.join(TASKS)}")


def dataset_dir() -> Path:
    return Path(os.environ.get("OGBENCH_DATA_DIR", "~/.ogbench/data")).expanduser()


def dataset_path(task: str) -> Path:
    return dataset_dir() / f"{task}.npz"


@cache
def _one_action_space_class(cls: type) -> type:
    """`cls` with one `action_space` per env instead of a property that builds a new Box at every access."""
    return type(cls.__name__, (cls,), {"action_space": property(lambda self: self._one_action_space)})


def keep_one_action_space(env: Any) -> None:
    """Give `env` one action space, so that seeding it seeds the random actions the env itself draws.

    OGBench's manipulation envs build a new, unseeded Box at every `action_space` access, and their reset takes a
    few random steps (`self.action_space.sample()`) before it records the goal observation: without this the goal
    observation differs between two resets with the same seed. Other envs already keep one space: left as they are.
    """
    unwrapped = env.unwrapped
    if unwrapped.action_space is unwrapped.action_space:
        return
    space = unwrapped.action_space
    unwrapped.__class__ = _one_action_space_class(type(unwrapped))
    unwrapped._one_action_space = space


class OGBenchEvalEnv:
    """EvalEnv over the env OGBench makes for a dataset; tasks are chosen with reset options."""

    def __init__(self, task: str) -> None:
        import warnings

        import ogbench

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.env = ogbench.make_env_and_datasets(task, env_only=True)
        keep_one_action_space(self.env)
        self.max_episode_steps = int(self.env.spec.max_episode_steps)

    @property
    def unwrapped(self) -> Any:
        return self.env.unwrapped

    def reset(self, task: EvalTask, seed: int) -> tuple[np.ndarray, np.ndarray]:
        np.random.seed(seed % (2**31))  # OGBench draws start/goal noise from np.random: seed it per episode
        self.env.action_space.seed(seed)  # and the random steps before the goal observation
        ob, info = self.env.reset(seed=seed, options={"render_goal": False, **task.options})
        return np.asarray(ob, dtype=np.float32), np.asarray(info["goal"], dtype=np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        ob, _, terminated, truncated, info = self.env.step(np.clip(action, -1.0, 1.0))
        return np.asarray(ob, dtype=np.float32), float(info["success"]), bool(terminated or truncated)


@dataclass(frozen=True)
class OGBenchSuite:
    name: str = "ogbench"
    description: str = "OGBench state-based datasets (published .npz), 5 evaluation tasks per env"
    tasks: tuple[str, ...] = TASKS

    @property
    def profiles(self) -> dict[str, Profile]:
        return paper_scale_profiles(cpu_eval_episodes=5)

    def dataset(self, task: str, profile: str) -> GoalDataset:
        from harness.data.loaders import load_ogbench_npz

        _check_task(task)
        data = load_ogbench_npz(
            dataset_path(task),
            hint=f"run `harness data fetch {task}` where there is network, or place {task}.npz in "
            f"{dataset_dir()} (OGBENCH_DATA_DIR)",
        )
        data.meta.update(suite=self.name, task=task, profile=profile, env_id=env_name(task))
        return data

    def fetch(self, task: str) -> Path:
        from suites.downloads import require_network

        _check_task(task)
        path = dataset_path(task)
        if path.is_file():
            return path
        names = f"{task}.npz and {task}-val.npz"
        require_network(DATASET_URL, f"download {names} from {DATASET_URL}/ by hand into {dataset_dir()}")
        import ogbench

        try:
            ogbench.download_datasets([task], str(dataset_dir()))
        except Exception as exc:  # urllib/OS errors mid-download: one line with the manual route
            raise DatasetError(
                f"downloading {names} failed ({type(exc).__name__}: {exc}); download them from "
                f"{DATASET_URL}/ by hand into {dataset_dir()}"
            ) from exc
        return path

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        _check_task(task)
        return tuple(EvalTask(f"task{i}", {"task_id": i}) for i in range(1, NUM_EVAL_TASKS + 1))

    def make_env(self, task: str) -> OGBenchEvalEnv:
        _check_task(task)
        return OGBenchEvalEnv(task)

    def score(self, progress: np.ndarray) -> float:
        return default_score(progress)

    def algo_overrides(self, task: str, algo: str) -> dict[str, Any]:
        _check_task(task)
        return {}


SUITE = OGBenchSuite()
