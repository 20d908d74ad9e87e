"""The offline pointmaze suite: OGBench's MuJoCo point mass in mazes, with data generated here.

Data follow OGBench's published pointmaze protocol: a BFS shortest-path oracle over maze cells gives
the direction to the next cell, the action is that unit direction plus Gaussian noise (std 0.5),
clipped to [-1, 1]. `navigate`: long episodes walking to successive random vertex cells; `stitch`:
many short episodes, each walking to a cell 4 BFS steps from its start and staying there.
Mazes: OGBench's medium / large / giant, plus `ultra` (the antmaze-ultra layout, same 12x16 size
as giant). Evaluation: 5 fixed (start, goal) cell pairs per maze, success within 1.0 of the goal
(OGBench's point-maze radius), score = success rate x 100.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import cache
from importlib.resources import files
from typing import Any

import numpy as np
from tqdm import tqdm

from harness.data.dataset import GoalDataset, from_trajectory_arrays
from harness.data.maze_oracle import MazeOracle, vertex_cells
from harness.errors import DatasetError, HarnessError
from harness.paths import data_dir
from harness.suite import EvalTask, Profile, default_score
from suites.settings import SettingsTable, resolve_settings

MAZES = ("medium", "large", "giant", "ultra")
DATASET_TYPES = ("navigate", "stitch")
ACTION_NOISE = 0.5
STITCH_CELLS = 4
MAZE_UNIT = 4.0
MAZE_OFFSET = 4.0  # OGBench: cell (i, j) centre is at (j * unit - 4, i * unit - 4)

# Evaluation tasks: medium/large/giant use OGBench's own 5 (init_ij, goal_ij) pairs (the env's
# `task_infos`); ultra's are ours, the first being antmaze-ultra's R -> G task.
ULTRA_EVAL_TASKS = (((1, 1), (10, 14)), ((10, 14), (1, 1)), ((1, 14), (10, 2)), ((8, 1), (1, 14)), ((3, 9), (10, 7)))
NUM_EVAL_TASKS = 5
EPISODE_LIMIT = {"medium": 1000, "large": 1000, "giant": 1000, "ultra": 2000}

# Per-(task, family) settings (suites/settings.py), applied in order.
# 1. OGBench's published HIQL settings for exactly these datasets (OGBench hyperparameters table,
#    pointmaze rows): AWR temperatures 3 / 3; high-level goals from the own trajectory only on
#    navigate, half random / half trajectory on stitch; discount 0.995 on giant. They are used for
#    the whole hierarchical family so HIQL, HGCBC, RD-HRL and its variants share one baseline
#    (temperatures only where there is a value: HGCBC / RD-HGCBC are behaviour cloning).
# 2. RD-HRL's TRE on point mazes. OGBench's point-maze data walk every corridor in both directions,
#    so a corridor cluster already has 3 successor clusters (itself and both neighbours) and the
#    paper's FDI > 0 rule (FDI*N+2 >= 3, tuned on antmaze-ultra with N = 60) marks nearly every
#    cluster a transition region (57 of 60 on medium). Requiring 4 successors keeps the junctions,
#    where trajectories meet and part (`harness data regions pointmaze-medium-navigate` draws the
#    regions training uses); N scales with the maze's free cells (medium 26 -> 20).
# All are overridable and sweepable with --set.
RDHRL_MAZE_TRE = {"medium": 20, "large": 35, "giant": 66, "ultra": 68}
ALGO_SETTINGS: SettingsTable = (
    ("pointmaze-*", "hierarchical-awr", {"low_alpha": 3.0, "high_alpha": 3.0}),
    ("pointmaze-*-navigate", "hierarchical", {"high_p_randomgoal": 0.0}),
    ("pointmaze-*-stitch", "hierarchical", {"high_p_randomgoal": 0.5}),
    ("pointmaze-giant-*", "hierarchical", {"discount": 0.995}),
    *((f"pointmaze-{maze}-*", "rdhrl", {"n_clusters": n, "min_future_clusters": 4})
      for maze, n in RDHRL_MAZE_TRE.items()),
)

# Dataset sizes (episodes, steps per episode) per profile. `paper` = OGBench's published sizes;
# `cpu` keeps them (each is ~1M steps and generates in about a minute on 2 cores); `smoke` is tiny.
DATASET_SIZES: dict[str, dict[str, tuple[int, int]]] = {
    "paper": {"navigate": (1000, 1001), "navigate-long": (500, 2001), "stitch": (5000, 201)},
    "cpu": {"navigate": (1000, 1001), "navigate-long": (500, 2001), "stitch": (5000, 201)},
    "smoke": {"navigate": (40, 201), "navigate-long": (40, 201), "stitch": (200, 51)},
}


def ultra_layout() -> dict[str, Any]:
    return json.loads(files("suites").joinpath("data/antmaze-ultra-layout.json").read_text())


def ultra_maze_map() -> np.ndarray:
    raw = ultra_layout()["maze_map"]
    return np.array([[1 if c == 1 else 0 for c in row] for row in raw], dtype=np.int64)


@cache
def _ultra_env_class() -> type:
    """OGBench's point-maze class with the antmaze-ultra map swapped in before the XML is built."""
    from ogbench.locomaze.maze import make_maze_env

    base = type(make_maze_env("point", "maze", maze_type="giant"))

    class UltraPointMaze(base):  # type: ignore[misc, valid-type]
        def update_tree(self, tree: Any) -> None:
            self.maze_map = ultra_maze_map()
            super().update_tree(tree)

        def set_tasks(self) -> None:
            self.task_infos = [
                dict(task_name=f"task{k + 1}", init_ij=a, init_xy=self.ij_to_xy(a), goal_ij=b, goal_xy=self.ij_to_xy(b))
                for k, (a, b) in enumerate(ULTRA_EVAL_TASKS)
            ]

    return UltraPointMaze


def make_maze(maze: str, terminate_at_goal: bool = True) -> Any:
    """The real OGBench MuJoCo point-maze env (unwrapped; no time limit)."""
    if maze == "ultra":
        return _ultra_env_class()(terminate_at_goal=terminate_at_goal)
    from ogbench.locomaze.maze import make_maze_env

    return make_maze_env("point", "maze", maze_type=maze, terminate_at_goal=terminate_at_goal)


def parse_task(task: str) -> tuple[str, str]:
    parts = task.split("-")
    if len(parts) != 3 or parts[0] != "pointmaze" or parts[1] not in MAZES or parts[2] not in DATASET_TYPES:
        raise HarnessError(f"unknown task {task!r}; valid choices: {', '.join(TASKS)}")
    return parts[1], parts[2]


def dataset_size(maze: str, kind: str, profile: str) -> tuple[int, int]:
    key = "navigate-long" if kind == "navigate" and maze in ("giant", "ultra") else kind
    return DATASET_SIZES[profile][key]


# ---------------------------------------------------------------- generation


def _episode_seed(task: str, seed: int, episode: int) -> int:
    return int.from_bytes(f"{task}|{seed}|{episode}".encode(), "little") % (2**32 - 1)


def _oracle_direction(env: Any, oracle: MazeOracle) -> np.ndarray:
    xy = env.get_xy()
    goal_ij = env.xy_to_ij(env.cur_goal_xy)
    sub_xy = np.asarray(env.ij_to_xy(oracle.next_cell(env.xy_to_ij(xy), goal_ij)))
    direction = sub_xy - xy
    return direction / (np.linalg.norm(direction) + 1e-6)


def _generate_episodes(args: tuple[str, int, list[int], int, float]) -> dict[str, np.ndarray]:
    """Roll out episodes `episodes` of `task` (one worker's share); deterministic per episode."""
    task, seed, episodes, steps, noise = args
    maze, kind = parse_task(task)
    env = make_maze(maze, terminate_at_goal=False)
    oracle = MazeOracle(env.maze_map)
    vertices = vertex_cells(env.maze_map)
    out: dict[str, list[np.ndarray]] = {"observations": [], "actions": [], "terminals": [], "qpos": [], "qvel": []}
    for ep in episodes:
        rng = np.random.default_rng(_episode_seed(task, seed, ep))
        np.random.seed(_episode_seed(task, seed, ep) % (2**31))  # the env draws reset noise from np.random
        init_ij = oracle.cells[rng.integers(len(oracle.cells))]
        if kind == "navigate":
            goal_ij = vertices[rng.integers(len(vertices))]
        else:
            near = oracle.cells_at_distance(init_ij, STITCH_CELLS)
            goal_ij = near[rng.integers(len(near))] if near else init_ij
        ob, _ = env.reset(seed=int(rng.integers(2**31)), options=dict(task_info=dict(init_ij=init_ij, goal_ij=goal_ij)))
        obs = np.empty((steps, ob.shape[0]), np.float32)
        acts = np.empty((steps, 2), np.float32)
        qpos = np.empty((steps, env.data.qpos.size), np.float32)
        qvel = np.empty((steps, env.data.qvel.size), np.float32)
        for t in range(steps):
            action = np.clip(_oracle_direction(env, oracle) + rng.normal(0.0, noise, 2), -1.0, 1.0)
            next_ob, _, _, _, info = env.step(action)
            obs[t], acts[t], qpos[t], qvel[t] = ob, action, info["prev_qpos"], info["prev_qvel"]
            if kind == "navigate" and info["success"]:
                env.set_goal(goal_ij=vertices[rng.integers(len(vertices))])
            ob = next_ob
        terminals = np.zeros(steps, bool)
        terminals[-1] = True
        for key, value in zip(out, (obs, acts, terminals, qpos, qvel)):
            out[key].append(value)
    return {k: np.concatenate(v) for k, v in out.items()}


def generate_arrays(
    task: str, profile: str, seed: int = 0, workers: int | None = None, noise: float = ACTION_NOISE,
    size: tuple[int, int] | None = None, progress: bool = True,
) -> dict[str, np.ndarray]:
    """OGBench-format arrays (observations, actions, terminals, qpos, qvel) for `task`.

    Deterministic given (task, profile size, seed): each episode has its own seed, so the result
    does not depend on the number of worker processes.
    """
    maze, kind = parse_task(task)
    num_episodes, steps = size or dataset_size(maze, kind, profile)
    workers = workers or min(os.cpu_count() or 1, 8)
    chunk = max(1, min(50, num_episodes // (4 * workers) or 1))
    starts = range(0, num_episodes, chunk)
    jobs = [(task, seed, list(range(s, min(s + chunk, num_episodes))), steps, noise) for s in starts]
    bar = tqdm(total=num_episodes * steps, desc=f"generate {task} [{profile}]", unit="step", disable=not progress)
    parts = []
    if workers == 1:
        results = map(_generate_episodes, jobs)
        for part in results:
            parts.append(part)
            bar.update(len(part["terminals"]))
    else:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            for part in pool.map(_generate_episodes, jobs):
                parts.append(part)
                bar.update(len(part["terminals"]))
    bar.close()
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


# ---------------------------------------------------------------- evaluation env


class PointMazeEvalEnv:
    """EvalEnv over the OGBench point maze: goal = the observation at the goal position."""

    def __init__(self, maze: str) -> None:
        self.env = make_maze(maze, terminate_at_goal=True)
        self.max_episode_steps = EPISODE_LIMIT[maze]
        self.maze = maze

    def reset(self, task: EvalTask, seed: int) -> tuple[np.ndarray, np.ndarray]:
        np.random.seed(seed % (2**31))  # OGBench's start/goal noise uses np.random
        ob, info = self.env.reset(seed=seed, options=task.options)
        return ob.astype(np.float32), np.asarray(info["goal"], np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        ob, _, terminated, truncated, info = self.env.step(np.clip(action, -1.0, 1.0))
        return ob.astype(np.float32), float(info["success"]), bool(terminated or truncated)


# ---------------------------------------------------------------- the suite


TASKS = tuple(f"pointmaze-{m}-{k}" for m in MAZES for k in DATASET_TYPES)


@dataclass(frozen=True)
class PointMazeSuite:
    name: str = "pointmaze"
    description: str = "OGBench point mass in medium/large/giant/ultra mazes; navigate & stitch data generated offline"
    tasks: tuple[str, ...] = TASKS

    @property
    def profiles(self) -> dict[str, Profile]:
        return {
            "paper": Profile("paper", train_steps=1_000_000, eval_every=100_000, eval_episodes=10),
            # cpu: one HIQL cell on medium-navigate (2x256 nets, batch 128) trains and evaluates in
            # about 3 minutes on 2 cores and reaches ~55-60% (OGBench: 79% at 1M steps, 3x512, batch 1024).
            "cpu": Profile("cpu", train_steps=18_000, eval_every=9_000, eval_episodes=10),
            "smoke": Profile("smoke", train_steps=200, eval_every=100, eval_episodes=2),
        }

    def dataset_path(self, task: str, profile: str, seed: int = 0) -> Any:
        parse_task(task)
        return data_dir() / "pointmaze" / f"{task}-{profile}-seed{seed}.npz"

    def generate(self, task: str, profile: str, seed: int = 0, workers: int | None = None) -> GoalDataset:
        """Generate (or reuse the cached) dataset, written atomically into $HARNESS_HOME."""
        path = self.dataset_path(task, profile, seed)
        if path.exists():
            try:
                return GoalDataset.load_npz(path, meta=self._meta(task, profile, seed))
            except DatasetError as exc:  # a file we generated: make it again (a user's file is never deleted)
                print(f"harness: {exc}; regenerating it", file=sys.stderr)
                path.unlink()
        from harness.data.loaders import write_ogbench_npz

        arrays = generate_arrays(task, profile, seed=seed, workers=workers)
        raw = path.with_name(path.stem + "-ogbench.npz")
        write_ogbench_npz(raw, **arrays)  # also keep the OGBench-format file, loadable by OGBench tools
        dataset = from_trajectory_arrays(
            arrays["observations"], arrays["actions"], arrays["terminals"], goal_dims=(0, 1),
            extras={"qpos": arrays["qpos"], "qvel": arrays["qvel"]}, meta=self._meta(task, profile, seed),
        )
        dataset.save_npz(path)
        return dataset

    def _meta(self, task: str, profile: str, seed: int) -> dict[str, Any]:
        maze, kind = parse_task(task)
        return {"suite": self.name, "task": task, "profile": profile, "seed": seed, "maze": maze, "kind": kind,
                "maze_map": self.maze_map(task).tolist(), "maze_unit": MAZE_UNIT, "maze_offset": MAZE_OFFSET}

    def dataset(self, task: str, profile: str) -> GoalDataset:
        return self.generate(task, profile)

    def maze_map(self, task: str) -> np.ndarray:
        maze, _ = parse_task(task)
        if maze == "ultra":
            return ultra_maze_map()
        return np.asarray(make_maze(maze).maze_map)

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        parse_task(task)
        return tuple(EvalTask(f"task{k}", {"task_id": k}) for k in range(1, NUM_EVAL_TASKS + 1))

    def make_env(self, task: str) -> PointMazeEvalEnv:
        maze, _ = parse_task(task)
        return PointMazeEvalEnv(maze)

    def score(self, progress: np.ndarray) -> float:
        return default_score(progress)

    def algo_overrides(self, task: str, algo: str) -> dict[str, Any]:
        """The rows of ALGO_SETTINGS that match `task` and `algo`'s family."""
        parse_task(task)
        return resolve_settings(ALGO_SETTINGS, task, algo)


SUITE = PointMazeSuite()
