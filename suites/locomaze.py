"""OGBench's locomotion mazes, shared by the pointmaze and antmaze suites: envs, layouts, data, evaluation.

Data follow OGBench's `data_gen_scripts/generate_locomaze.py`: a BFS shortest-path oracle over maze
cells gives the unit direction to the next cell; the point mass takes that direction as its action,
the ant feeds (its observation without xy, the direction) to a learned directional controller
(`suites/ant_expert.py`); Gaussian action noise (point 0.5, ant 0.2) is added and the action clipped
to [-1, 1]. `navigate`: episodes walk to successive random vertex cells; `stitch`: many short
episodes, each walking to a cell 4 BFS steps from its start. Sizes (episodes x steps): navigate
1000 x 1001 (giant and ultra 500 x 2001), stitch 5000 x 201. Mazes: OGBench's medium / large / giant
and `ultra` (the antmaze-ultra layout, 12 x 16 like giant). Evaluation: OGBench's 5 (start, goal)
cell pairs per maze (ultra: ours, the first being antmaze-ultra's R -> G), success within OGBench's
goal radius (point 1.0, ant 0.5).

Dataset meta keys read by the engine's views (`harness data plot`, `harness rollouts`): `maze_map`
(rows of 0 free / 1 wall), `maze_unit` and `maze_offset` (one number, or (x, y): cell (i, j) is
centred at (j * unit - offset_x, i * unit - offset_y)); `maze_meta` writes them, `harness.data.maze.maze_of`
reads them.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np

from harness.data.dataset import GoalDataset
from harness.errors import HarnessError
from harness.paths import data_dir
from harness.suite import EvalTask
from suites import generation
from suites.maze_oracle import MazeOracle, vertex_cells

LOCOS = ("point", "ant")
MAZES = ("medium", "large", "giant", "ultra")
DATASET_TYPES = ("navigate", "stitch")
ACTION_NOISE = {"point": 0.5, "ant": 0.2}
STITCH_CELLS = 4
MAZE_UNIT = 4.0
MAZE_OFFSET = 4.0  # OGBench: cell (i, j) centre is at (j * unit - 4, i * unit - 4)
ULTRA_EVAL_TASKS = (((1, 1), (10, 14)), ((10, 14), (1, 1)), ((1, 14), (10, 2)), ((8, 1), (1, 14)), ((3, 9), (10, 7)))
NUM_EVAL_TASKS = 5
# OGBench's time limits: pointmaze-* and antmaze-{medium,large,giant} 1000; ultra (ours) 2000.
EPISODE_LIMIT = {"medium": 1000, "large": 1000, "giant": 1000, "ultra": 2000}

# RD-HRL's TRE cluster count N per maze on these data (scaled with the maze's free cells; see the
# settings tables in suites/pointmaze.py and suites/antmaze.py).
RDHRL_MAZE_TRE = {"medium": 20, "large": 35, "giant": 66, "ultra": 68}

# Dataset sizes (episodes, steps per episode) per profile. `paper` = OGBench's published sizes;
# `cpu` keeps them (each is ~1M steps); `smoke` is tiny.
DATASET_SIZES: dict[str, dict[str, tuple[int, int]]] = {
    "paper": {"navigate": (1000, 1001), "navigate-long": (500, 2001), "stitch": (5000, 201)},
    "cpu": {"navigate": (1000, 1001), "navigate-long": (500, 2001), "stitch": (5000, 201)},
    "smoke": {"navigate": (40, 201), "navigate-long": (40, 201), "stitch": (200, 51)},
}


def dataset_size(maze: str, kind: str, profile: str) -> tuple[int, int]:
    key = "navigate-long" if kind == "navigate" and maze in ("giant", "ultra") else kind
    return DATASET_SIZES[profile][key]


# ---------------------------------------------------------------- layouts and envs


def ultra_layout() -> dict[str, Any]:
    """suites/data/antmaze-ultra-layout.json: the antmaze-ultra map (D4RL orientation, 'R'/'G' cells) and files."""
    return json.loads(files("suites").joinpath("data/antmaze-ultra-layout.json").read_text())


def ultra_maze_map() -> np.ndarray:
    """The ultra layout as OGBench's maze_map (1 wall, 0 free)."""
    raw = ultra_layout()["maze_map"]
    return np.array([[1 if c == 1 else 0 for c in row] for row in raw], dtype=np.int64)


def maze_meta(maze_map: np.ndarray) -> dict[str, Any]:
    """The dataset meta keys the engine's views read (see the module docstring)."""
    return {"maze_map": np.asarray(maze_map).tolist(), "maze_unit": MAZE_UNIT, "maze_offset": MAZE_OFFSET}


@cache
def _ultra_env_class(loco: str) -> type:
    """OGBench's maze class of `loco` with the antmaze-ultra map swapped in before the XML is built."""
    from ogbench.locomaze.maze import make_maze_env

    base = type(make_maze_env(loco, "maze", maze_type="giant"))

    class UltraMaze(base):  # type: ignore[misc, valid-type]
        def update_tree(self, tree: Any) -> None:
            self.maze_map = ultra_maze_map()
            super().update_tree(tree)

        def set_tasks(self) -> None:
            self.task_infos = [
                dict(task_name=f"task{k + 1}", init_ij=a, init_xy=self.ij_to_xy(a), goal_ij=b, goal_xy=self.ij_to_xy(b))
                for k, (a, b) in enumerate(ULTRA_EVAL_TASKS)
            ]

    return UltraMaze


def make_maze(loco: str, maze: str, terminate_at_goal: bool = True) -> Any:
    """The real OGBench MuJoCo maze env of `loco` ("point" / "ant"), unwrapped (no time limit)."""
    if maze == "ultra":
        return _ultra_env_class(loco)(terminate_at_goal=terminate_at_goal)
    from ogbench.locomaze.maze import make_maze_env

    return make_maze_env(loco, "maze", maze_type=maze, terminate_at_goal=terminate_at_goal)


def maze_map(loco: str, maze: str) -> np.ndarray:
    return ultra_maze_map() if maze == "ultra" else np.asarray(make_maze(loco, maze).maze_map)


# ---------------------------------------------------------------- generation


def oracle_direction(env: Any, oracle: MazeOracle, final_goal: bool = False) -> np.ndarray:
    """Unit vector from the agent's xy to the centre of the next cell on a shortest path to the goal
    (OGBench's oracle: in the goal's own cell, that cell's centre). `final_goal`: in the goal's cell,
    towards the goal itself (OGBench's goals lie up to 1 from their cell's centre, twice the ant's
    success radius, so the data oracle alone need not end within it)."""
    xy = env.get_xy()
    goal_ij = env.xy_to_ij(env.cur_goal_xy)
    here = env.xy_to_ij(xy)
    target = (
        env.cur_goal_xy
        if final_goal and tuple(here) == tuple(goal_ij)
        else env.ij_to_xy(oracle.next_cell(here, goal_ij))
    )
    sub_xy = np.asarray(target)
    direction = sub_xy - xy
    return direction / (np.linalg.norm(direction) + 1e-6)


def ant_expert_path() -> Path:
    """The expert generation uses: $HARNESS_ANT_EXPERT if set (your own, or a test's), else the shipped one."""
    override = os.environ.get("HARNESS_ANT_EXPERT")
    return Path(override) if override else Path(str(files("suites").joinpath("data/ant_expert.npz")))


Controller = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (observation, oracle direction) -> action


@cache
def _shipped_ant_expert() -> Any:
    from suites.ant_expert import ExpertPolicy

    return ExpertPolicy()


def ant_controller(expert: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> Controller:
    """The ant expert's action for (the observation without its xy, the direction): OGBench's agent_ob."""
    return lambda ob, direction: expert(ob[None, 2:], direction[None])[0]


def controller(loco: str) -> Controller:
    """The noiseless data-collection action: the direction itself (point) or the shipped ant expert's."""
    if loco == "point":
        return lambda ob, direction: direction
    return ant_controller(_shipped_ant_expert())


def _start_and_goal(
    rng: np.random.Generator, kind: str, oracle: MazeOracle, vertices: list[tuple[int, int]]
) -> tuple[tuple[int, int], tuple[int, int]]:
    init_ij = oracle.cells[rng.integers(len(oracle.cells))]
    if kind == "navigate":
        return init_ij, vertices[rng.integers(len(vertices))]
    near = oracle.cells_at_distance(init_ij, STITCH_CELLS)
    return init_ij, near[rng.integers(len(near))] if near else init_ij


def _generate_episodes(args: tuple[str, str, str, str, int, list[int], int, float]) -> dict[str, np.ndarray]:
    """Roll out episodes `episodes` of `task` (one worker's share); deterministic per episode."""
    task, loco, maze, kind, seed, episodes, steps, noise = args
    env = make_maze(loco, maze, terminate_at_goal=False)
    oracle = MazeOracle(env.maze_map)
    vertices = vertex_cells(env.maze_map)
    act = controller(loco)
    action_dim = env.action_space.shape[0]
    out: dict[str, list[np.ndarray]] = {"observations": [], "actions": [], "terminals": [], "qpos": [], "qvel": []}
    for ep in episodes:
        episode_seed = generation.episode_seed(task, seed, ep)
        rng = np.random.default_rng(episode_seed)
        np.random.seed(episode_seed % (2**31))  # the env draws reset/goal noise from np.random
        init_ij, goal_ij = _start_and_goal(rng, kind, oracle, vertices)
        env.action_space.seed(episode_seed)
        ob, _ = env.reset(seed=int(rng.integers(2**31)), options=dict(task_info=dict(init_ij=init_ij, goal_ij=goal_ij)))
        obs = np.empty((steps, ob.shape[0]), np.float32)
        acts = np.empty((steps, action_dim), np.float32)
        qpos = np.empty((steps, env.data.qpos.size), np.float32)
        qvel = np.empty((steps, env.data.qvel.size), np.float32)
        for t in range(steps):
            action = np.clip(act(ob, oracle_direction(env, oracle)) + rng.normal(0.0, noise, action_dim), -1.0, 1.0)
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


def _single_threaded_worker() -> None:
    """Each generation worker is one process on one core: keep XLA (the ant expert) to one thread."""
    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")


def generate_arrays(
    task: str,
    loco: str,
    maze: str,
    kind: str,
    size: tuple[int, int],
    seed: int = 0,
    workers: int | None = None,
    noise: float | None = None,
    progress: bool = True,
    label: str = "",
) -> dict[str, np.ndarray]:
    """OGBench-format arrays (observations, actions, terminals, qpos, qvel) for `task`.

    Deterministic given (task, size, seed): each episode has its own seed, so the result does not
    depend on the number of worker processes.
    """
    num_episodes, steps = size
    noise = ACTION_NOISE[loco] if noise is None else noise
    workers = generation.worker_count(workers)
    jobs = [
        (task, loco, maze, kind, seed, episodes, steps, noise)
        for episodes in generation.episode_chunks(num_episodes, workers)
    ]
    return generation.run_episode_jobs(
        _generate_episodes,
        jobs,
        num_episodes * steps,
        f"generate {task}{label}",
        workers,
        progress,
        initializer=_single_threaded_worker,
    )


# ---------------------------------------------------------------- evaluation


def eval_tasks() -> tuple[EvalTask, ...]:
    """OGBench's 5 evaluation tasks (the env's `task_infos`), chosen through reset's `task_id` option."""
    return tuple(EvalTask(f"task{k}", {"task_id": k}) for k in range(1, NUM_EVAL_TASKS + 1))


def seeded_reset(env: Any, seed: int, options: dict[str, Any]) -> tuple[np.ndarray, dict[str, Any]]:
    """Reset an OGBench maze env so that the episode depends on `seed` alone."""
    np.random.seed(seed % (2**31))  # OGBench's start/goal noise uses np.random
    env.action_space.seed(seed)  # the random steps before the goal observation is taken
    return env.reset(seed=seed, options=options)


class LocoMazeEvalEnv:
    """EvalEnv over an OGBench maze: the goal fed to the agent is the env's goal observation."""

    def __init__(self, loco: str, maze: str) -> None:
        self.env = make_maze(loco, maze, terminate_at_goal=True)
        self.max_episode_steps = EPISODE_LIMIT[maze]
        self.maze = maze

    def reset(self, task: EvalTask, seed: int) -> tuple[np.ndarray, np.ndarray]:
        ob, info = seeded_reset(self.env, seed, task.options)
        return ob.astype(np.float32), np.asarray(info["goal"], np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        ob, _, terminated, truncated, info = self.env.step(np.clip(action, -1.0, 1.0))
        return ob.astype(np.float32), float(info["success"]), bool(terminated or truncated)


# ---------------------------------------------------------------- a family of generated tasks


@dataclass(frozen=True)
class GeneratedMazes:
    """The generated tasks `{prefix}-{maze}-{kind}` of one locomotion agent: data, envs, evaluation.

    Datasets are generated on first use and cached under $HARNESS_HOME/data/<directory>/ (written
    atomically, with the OGBench-format npz beside the harness one); a damaged cached file is
    named in one line and generated again.
    """

    loco: str
    prefix: str
    directory: str
    goal_dims: tuple[int, ...] | None  # point: its xy (the whole observation); ant: None (full-state goals)

    @property
    def tasks(self) -> tuple[str, ...]:
        return tuple(f"{self.prefix}-{m}-{k}" for m in MAZES for k in DATASET_TYPES)

    def owns(self, task: str) -> bool:
        return task in self.tasks

    def beyond_medium(self, train_steps: int, eval_every: int) -> dict[str, tuple[int, int]]:
        """`Profile.task_budgets` giving every task of the mazes larger than medium this budget."""
        return {t: (train_steps, eval_every) for t in self.tasks if self.parse(t)[0] != "medium"}

    def parse(self, task: str) -> tuple[str, str]:
        if not self.owns(task):
            raise HarnessError(f"unknown task {task!r}; valid choices: {', '.join(self.tasks)}")
        _, maze, kind = task.split("-")
        return maze, kind

    def dataset_path(self, task: str, profile: str, seed: int = 0) -> Path:
        self.parse(task)
        return data_dir() / self.directory / f"{task}-{profile}-seed{seed}.npz"

    def arrays(
        self,
        task: str,
        profile: str,
        seed: int = 0,
        workers: int | None = None,
        noise: float | None = None,
        size: tuple[int, int] | None = None,
        progress: bool = True,
    ) -> dict[str, np.ndarray]:
        maze, kind = self.parse(task)
        return generate_arrays(
            task,
            self.loco,
            maze,
            kind,
            size or dataset_size(maze, kind, profile),
            seed=seed,
            workers=workers,
            noise=noise,
            progress=progress,
            label=f" [{profile}]",
        )

    def generate(self, task: str, profile: str, seed: int = 0, workers: int | None = None) -> GoalDataset:
        """Generate (or reuse the cached) dataset."""
        return generation.cached_dataset(
            self.dataset_path(task, profile, seed),
            self.meta(task, profile, seed),
            self.goal_dims,
            lambda: {"": self.arrays(task, profile, seed=seed, workers=workers)},
        )

    def meta(self, task: str, profile: str, seed: int) -> dict[str, Any]:
        maze, kind = self.parse(task)
        return {
            "task": task,
            "profile": profile,
            "seed": seed,
            "maze": maze,
            "kind": kind,
            "loco": self.loco,
            **maze_meta(maze_map(self.loco, maze)),
        }

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        self.parse(task)
        return eval_tasks()

    def make_env(self, task: str) -> LocoMazeEvalEnv:
        maze, _ = self.parse(task)
        return LocoMazeEvalEnv(self.loco, maze)


def oracle_success_rate(loco: str, maze: str, act: Controller, episodes_per_task: int = 10, seed: int = 0) -> float:
    """Share of noiseless oracle-driven episodes (OGBench's 5 evaluation tasks) that reach their goal:
    the quality gate of a data-collection controller. The oracle leads to the goal itself in its last
    cell (`oracle_direction(final_goal=True)`), so a failure is the controller's (a fall, a wall)."""
    env = LocoMazeEvalEnv(loco, maze)
    oracle = MazeOracle(env.env.maze_map)
    successes = []
    for task in eval_tasks():
        for episode in range(episodes_per_task):
            ob, _ = env.reset(task, seed + 1000 * task.options["task_id"] + episode)
            success = 0.0
            for _ in range(env.max_episode_steps):
                ob, success, done = env.step(act(ob, oracle_direction(env.env, oracle, final_goal=True)))
                if done:
                    break
            successes.append(success)
    return float(np.mean(successes))
