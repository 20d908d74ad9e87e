"""The offline pointmaze suite: OGBench's MuJoCo point mass in mazes, with data generated here.

Envs, layouts, the data protocol (BFS oracle + Gaussian noise 0.5; `navigate` and `stitch`) and
evaluation are OGBench's locomaze ones, shared with the antmaze suite (suites/locomaze.py), as are
the mazes: every maze declared there (medium / large / giant, plus `ultra`, the antmaze-ultra layout).
Evaluation: 5 fixed (start, goal) cell pairs per maze, success within 1.0 of the goal (OGBench's
point-maze radius), score = success rate x 100.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from harness.data.dataset import GoalDataset
from harness.suite import EvalTask, Profile, default_score
from suites import locomaze
from suites.settings import SettingsTable, resolve_settings

# Per-(task, family) settings (suites/settings.py), applied in order: OGBench's published HIQL settings
# for exactly these datasets (OGBench hyperparameters table, pointmaze rows): AWR temperatures 3 / 3;
# high-level goals from the own trajectory only on navigate, half random / half trajectory on stitch.
# They are used for the whole hierarchical family so HIQL, HGCBC, RD-HRL and its variants share one
# baseline (temperatures only where there is a value: HGCBC / RD-HGCBC are behaviour cloning). Then
# each maze's own rows, from its declaration in suites/locomaze.py (RD-HRL's TRE, giant's discount).
# All are overridable and sweepable with --set.
ALGO_SETTINGS: SettingsTable = (
    ("pointmaze-*", "hierarchical-awr", {"low_alpha": 3.0, "high_alpha": 3.0}),
    ("pointmaze-*-navigate", "hierarchical", {"high_p_randomgoal": 0.0}),
    ("pointmaze-*-stitch", "hierarchical", {"high_p_randomgoal": 0.5}),
)

MAZES_DATA = locomaze.GeneratedMazes(loco="point", prefix="pointmaze", directory="pointmaze", goal_dims=(0, 1))


# ---------------------------------------------------------------- the suite


@dataclass(frozen=True)
class PointMazeSuite:
    name: str = "pointmaze"
    description: str = "OGBench point mass in medium/large/giant/ultra mazes; navigate & stitch data generated offline"

    @property
    def tasks(self) -> tuple[str, ...]:
        return MAZES_DATA.tasks

    @property
    def profiles(self) -> dict[str, Profile]:
        return {
            "paper": Profile("paper", train_steps=1_000_000, eval_every=100_000, eval_episodes=10),
            # cpu: 2x256 nets, batch 128 (the algorithms' cpu configs); its cost per cell and scores against
            # OGBench's 1M-update numbers are measured in reports/ (pointmaze-medium-cpu.md, rdhrl-diagnosis.md).
            # Medium: 18k updates. The larger mazes: 50k, where HIQL's curves on large-navigate (flat from
            # 30k) and large-stitch (0 up to 30k) have resolved (reports/pointmaze-cpu-calibration.md);
            # giant and ultra are not calibrated and get large's.
            "cpu": Profile(
                "cpu",
                train_steps=18_000,
                eval_every=9_000,
                eval_episodes=10,
                task_budgets=MAZES_DATA.beyond_medium(50_000, 10_000),
            ),
            "smoke": Profile("smoke", train_steps=200, eval_every=100, eval_episodes=2),
        }

    def dataset_path(self, task: str, profile: str, seed: int = 0) -> Path:
        return MAZES_DATA.dataset_path(task, profile, seed)

    def generate(self, task: str, profile: str, seed: int = 0, workers: int | None = None) -> GoalDataset:
        return MAZES_DATA.generate(task, profile, seed, workers)

    def dataset(self, task: str, profile: str) -> GoalDataset:
        return MAZES_DATA.generate(task, profile)

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        return MAZES_DATA.eval_tasks(task)

    def make_env(self, task: str) -> locomaze.LocoMazeEvalEnv:
        return MAZES_DATA.make_env(task)

    def score(self, progress: np.ndarray) -> float:
        return default_score(progress)

    def algo_overrides(self, task: str, algo: str) -> dict[str, Any]:
        """The rows of ALGO_SETTINGS, then of `task`'s maze, that match `task` and `algo`'s family."""
        MAZES_DATA.parse(task)
        return resolve_settings((*ALGO_SETTINGS, *MAZES_DATA.settings()), task, algo)


SUITE = PointMazeSuite()
