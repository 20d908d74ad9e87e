"""D4RL FrankaKitchen suite: kitchen-{partial,mixed,complete} from Minari `D4RL/kitchen/*-v2`.

Observations follow HIQL: the first 30 dims of D4RL's kitchen observation, i.e. the full MuJoCo qpos
(9 robot joints + 21 object joints). gymnasium-robotics' FrankaKitchen-v1 observation is
(robot qpos 9, robot qvel 9, object qpos 21, object qvel 20); the 30 dims are its slices 0:9 and 18:39.

Goal (HIQL's evaluation): D4RL's 30-dim goal vector (zeros, with each of the task's 4 subtasks' target
joint values written at its object indices) whose robot dims 0:9 are replaced by the robot joints of
a reset state (HIQL takes them from the dataset's first observation, itself a reset state; here they
are the evaluation episode's own reset state). Progress = completed subtasks / 4 (the env's
`info['episode_task_completions']`; a subtask is complete when its joints are within 0.3 of the
target), score = progress x 100.
Evaluation env: FrankaKitchen-v1 with the dataset's 4 tasks, 280 steps, ending when all 4 are done.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from harness.data.dataset import GoalDataset
from harness.errors import DatasetError, HarnessError
from harness.suite import EvalTask, Profile, default_score, paper_scale_profiles
from suites.settings import SettingsTable, resolve_settings

KINDS = ("partial", "mixed", "complete")
TASKS = tuple(f"kitchen-{k}" for k in KINDS)
MINARI_IDS = {f"kitchen-{k}": f"D4RL/kitchen/{k}-v2" for k in KINDS}
ENV_ID = "FrankaKitchen-v1"
EPISODE_STEPS = 280
# The 4 subtasks of each D4RL kitchen dataset (the tasks_to_complete of Minari's env spec).
SUBTASKS = {
    "kitchen-partial": ("microwave", "kettle", "light switch", "slide cabinet"),
    "kitchen-mixed": ("microwave", "kettle", "bottom burner", "light switch"),
    "kitchen-complete": ("microwave", "kettle", "light switch", "slide cabinet"),
}
ROBOT_DIMS = 9
QPOS_INDEX = np.r_[0:9, 18:39]  # FrankaKitchen-v1 'observation' -> the 30-dim qpos HIQL uses
OBS_DIM = 30
RAW_OBS_DIM = 59


def parse_task(task: str) -> str:
    if task not in TASKS:
        raise HarnessError(f"unknown task {task!r}; valid choices: {', '.join(TASKS)}")
    return task.split("-")[1]


def kitchen_observation(ob: dict[str, Any]) -> np.ndarray:
    return np.asarray(ob["observation"], dtype=np.float32)[QPOS_INDEX]


def kitchen_goal(task: str, robot_qpos: np.ndarray) -> np.ndarray:
    """HIQL's goal: D4RL's goal vector (targets of the 4 subtasks, zeros elsewhere), robot dims 0:9 given."""
    from gymnasium_robotics.envs.franka_kitchen.kitchen_env import OBS_ELEMENT_GOALS, OBS_ELEMENT_INDICES

    goal = np.zeros(OBS_DIM, dtype=np.float32)
    goal[:ROBOT_DIMS] = robot_qpos[:ROBOT_DIMS]
    for subtask in SUBTASKS[task]:
        goal[OBS_ELEMENT_INDICES[subtask]] = OBS_ELEMENT_GOALS[subtask]
    return goal


class KitchenEvalEnv:
    """EvalEnv over FrankaKitchen-v1: progress = completed subtasks / 4."""

    def __init__(self, task: str) -> None:
        import warnings

        import gymnasium as gym

        from suites.antmaze import _register_gymnasium_robotics

        parse_task(task)
        self.task = task
        _register_gymnasium_robotics()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.env = gym.make(ENV_ID, tasks_to_complete=list(SUBTASKS[task]), max_episode_steps=EPISODE_STEPS)
        self.max_episode_steps = EPISODE_STEPS
        self.num_subtasks = len(SUBTASKS[task])

    @property
    def unwrapped(self) -> Any:
        return self.env.unwrapped

    def reset(self, task: EvalTask, seed: int) -> tuple[np.ndarray, np.ndarray]:
        ob, _ = self.env.reset(seed=seed)
        obs = kitchen_observation(ob)
        return obs, kitchen_goal(self.task, obs)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        ob, _, terminated, truncated, info = self.env.step(np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0))
        progress = len(set(info["episode_task_completions"]) & set(SUBTASKS[self.task])) / self.num_subtasks
        return kitchen_observation(ob), float(progress), bool(terminated or truncated)


# Per-(task, family) settings (suites/settings.py): HIQL's README runs its IQL baseline on kitchen
# with AWR temperature 1 and expectile 0.7.
ALGO_SETTINGS: SettingsTable = (("*", "gciql", {"alpha": 1.0, "expectile": 0.7}),)


@dataclass(frozen=True)
class KitchenSuite:
    name: str = "kitchen"
    description: str = "D4RL FrankaKitchen partial/mixed/complete (Minari), 30-dim qpos, 4 subtasks"
    tasks: tuple[str, ...] = TASKS

    @property
    def profiles(self) -> dict[str, Profile]:
        return paper_scale_profiles()

    def dataset(self, task: str, profile: str) -> GoalDataset:
        from harness.data.loaders import load_minari

        parse_task(task)
        data = load_minari(
            MINARI_IDS[task],
            observation_keys=["observation"],
            hint=f"run `harness data fetch {task}` where there is network",
        )
        if data.obs_dim != RAW_OBS_DIM:
            raise DatasetError(
                f"Minari dataset {MINARI_IDS[task]!r} has {data.obs_dim}-dim observations, expected "
                "FrankaKitchen-v1's 59; fetch it again"
            )
        return dataclasses.replace(
            data,
            observations=data.observations[:, QPOS_INDEX],
            next_observations=data.next_observations[:, QPOS_INDEX],
            meta={
                **data.meta,
                "suite": self.name,
                "task": task,
                "profile": profile,
                "minari_id": MINARI_IDS[task],
                "subtasks": list(SUBTASKS[task]),
            },
        )

    def fetch(self, task: str) -> Path:
        from suites.downloads import fetch_minari

        parse_task(task)
        return fetch_minari(MINARI_IDS[task])

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        parse_task(task)
        return (EvalTask("all-subtasks"),)

    def make_env(self, task: str) -> KitchenEvalEnv:
        return KitchenEvalEnv(task)

    def score(self, progress: np.ndarray) -> float:
        return default_score(progress)

    def algo_overrides(self, task: str, algo: str) -> dict[str, Any]:
        """The rows of ALGO_SETTINGS that match `task` and `algo`'s family."""
        parse_task(task)
        return resolve_settings(ALGO_SETTINGS, task, algo)


SUITE = KitchenSuite()
