"""OGBench's locomotion mazes, shared by the pointmaze and antmaze suites: envs, layouts, data, evaluation.

Data follow OGBench's `data_gen_scripts/generate_locomaze.py`: a BFS shortest-path oracle over maze
cells gives the unit direction to the next cell; the point mass takes that direction as its action,
the ant feeds (its observation without xy, the direction) to a learned directional controller
(`suites/ant_expert.py`); Gaussian action noise (point 0.5, ant 0.2) is added and the action clipped
to [-1, 1]. `navigate`: episodes walk to successive random vertex cells; `stitch`: many short
episodes, each walking to a cell 4 BFS steps from its start. Evaluation: OGBench's 5 (start, goal)
cell pairs per maze (ultra: ours, the first being antmaze-ultra's R -> G), success within OGBench's
goal radius (point 1.0, ant 0.5).

A maze is declared once, as a `LocoMaze` in `MAZES` (layout, cell size, dataset sizes per task kind,
evaluation time limit, per-family settings rows); both suites read the declarations when asked, so a
maze added there is a task `{pointmaze,antmaze}-<maze>-{navigate,stitch}` of each, with its settings.
Mazes: OGBench's medium / large / giant and `ultra` (the antmaze-ultra layout, 12 x 16 like giant).

Dataset meta keys read by the engine's views (`harness data plot`, `harness rollouts`) are
`harness.data.maze`'s: `Maze.as_meta` writes them, `maze_of` reads them.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from fnmatch import fnmatch
from functools import cache
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np

from harness.data.dataset import GoalDataset
from harness.data.maze import Maze
from harness.errors import HarnessError
from harness.paths import data_dir
from harness.suite import EvalTask
from suites import generation
from suites.maze_oracle import MazeOracle, vertex_cells
from suites.settings import SettingsTable

DATASET_TYPES = ("navigate", "stitch")
ACTION_NOISE = {"point": 0.5, "ant": 0.2}
STITCH_CELLS = 4
MAZE_UNIT = 4.0
MAZE_OFFSET = 4.0  # OGBench: cell (i, j) centre is at (j * unit - 4, i * unit - 4)
NUM_EVAL_TASKS = 5

Ij = tuple[int, int]  # a maze cell (row, column)
Sizes = Mapping[str, tuple[int, int]]  # profile -> (episodes, steps per episode)

# Dataset sizes per profile. `paper` = OGBench's published sizes; `cpu` keeps them (each is ~1M steps);
# `smoke` is tiny. The giant mazes' navigate data are half as many episodes, twice as long.
NAVIGATE: Sizes = {"paper": (1000, 1001), "cpu": (1000, 1001), "smoke": (40, 201)}
NAVIGATE_LONG: Sizes = {"paper": (500, 2001), "cpu": (500, 2001), "smoke": (40, 201)}
STITCH: Sizes = {"paper": (5000, 201), "cpu": (5000, 201), "smoke": (200, 51)}

# Rows every generated maze task takes, in both suites, before its maze's own: RD-HRL's TRE on this data
# protocol. Its data walk every corridor in both directions, so a corridor cluster already has 3
# successor clusters (itself and both neighbours) and the paper's FDI > 0 rule (FDI*N+2 >= 3, tuned on
# antmaze-ultra with N = 60) marks nearly every cluster a transition region (57 of 60 on pointmaze-medium).
# Requiring 4 successors keeps the junctions, where trajectories meet and part (`harness data view
# pointmaze-medium-navigate --algo rdhrl` draws the regions training uses).
PROTOCOL_SETTINGS: SettingsTable = (("*", "rdhrl", {"min_future_clusters": 4}),)


def ultra_layout() -> dict[str, Any]:
    """suites/data/antmaze-ultra-layout.json: the antmaze-ultra map (D4RL orientation, 'R'/'G' cells) and files."""
    return json.loads(files("suites").joinpath("data/antmaze-ultra-layout.json").read_text())


ULTRA_WALLS = tuple(tuple(1 if c == 1 else 0 for c in row) for row in ultra_layout()["maze_map"])
ULTRA_EVAL_TASKS = (((1, 1), (10, 14)), ((10, 14), (1, 1)), ((1, 14), (10, 2)), ((8, 1), (1, 14)), ((3, 9), (10, 7)))


@dataclass(frozen=True)
class LocoMaze:
    """One maze of the generated suites, declared once.

    `settings`: (task glob, family, fields) rows (suites/settings.py) for this maze's tasks only, in
    every maze suite: `*` reaches all of them, `antmaze-*` the ant's. `sizes`: per task kind, the
    dataset size of each profile. `layout` (1 wall, 0 free) and `eval_cells` (its (start, goal) cell
    pairs) come together, for a maze OGBench does not have; without them, OGBench's maze `name`.
    """

    name: str
    episode_limit: int  # evaluation time limit, steps
    settings: SettingsTable = ()
    sizes: Mapping[str, Sizes] = field(default_factory=lambda: {"navigate": NAVIGATE, "stitch": STITCH})
    layout: tuple[tuple[int, ...], ...] | None = None
    eval_cells: tuple[tuple[Ij, Ij], ...] = ()
    unit: float = MAZE_UNIT  # a cell's side

    def __post_init__(self) -> None:
        if (self.layout is None) != (not self.eval_cells):
            raise HarnessError(f"maze {self.name!r}: a layout needs its eval_cells, and eval_cells a layout")

    def dataset_size(self, kind: str, profile: str) -> tuple[int, int]:
        """(episodes, steps per episode) of its `kind` data at `profile`."""
        return self.sizes[kind][profile]

    @property
    def num_eval_tasks(self) -> int:
        return len(self.eval_cells) or NUM_EVAL_TASKS

    def env(self, loco: str, terminate_at_goal: bool = True) -> Any:
        """The real OGBench MuJoCo maze env of `loco` ("point" / "ant") in this maze, unwrapped (no time limit)."""
        if self.layout is None:
            from ogbench.locomaze.maze import make_maze_env

            return make_maze_env(
                loco, "maze", maze_type=self.name, maze_unit=self.unit, terminate_at_goal=terminate_at_goal
            )
        env_class = _layout_env_class(loco, self.layout, self.eval_cells)
        return env_class(maze_unit=self.unit, terminate_at_goal=terminate_at_goal)

    def walls(self, loco: str) -> np.ndarray:
        """Its map as OGBench's maze_map (1 wall, 0 free)."""
        return np.array(self.layout, dtype=np.int64) if self.layout is not None else np.asarray(self.env(loco).maze_map)


# The declared mazes. The cluster counts N of RD-HRL's TRE scale with the maze's free cells (medium
# 26 -> 20). Discount 0.995 on giant: OGBench's published HIQL settings (hyperparameters table); on
# the ant's ultra too (the same size as giant).
MAZES: tuple[LocoMaze, ...] = (
    LocoMaze("medium", episode_limit=1000, settings=(("*", "rdhrl", {"n_clusters": 20}),)),
    LocoMaze("large", episode_limit=1000, settings=(("*", "rdhrl", {"n_clusters": 35}),)),
    LocoMaze(
        "giant",
        episode_limit=1000,
        sizes={"navigate": NAVIGATE_LONG, "stitch": STITCH},
        settings=(("*", "hierarchical", {"discount": 0.995}), ("*", "rdhrl", {"n_clusters": 66})),
    ),
    LocoMaze(
        "ultra",
        episode_limit=2000,  # ours: OGBench's pointmaze-* and antmaze-{medium,large,giant} have 1000
        sizes={"navigate": NAVIGATE_LONG, "stitch": STITCH},
        settings=(("antmaze-*", "hierarchical", {"discount": 0.995}), ("*", "rdhrl", {"n_clusters": 68})),
        layout=ULTRA_WALLS,
        eval_cells=ULTRA_EVAL_TASKS,
    ),
)


def maze_named(name: str) -> LocoMaze:
    """The declaration of maze `name` in MAZES."""
    for maze in MAZES:
        if maze.name == name:
            return maze
    raise HarnessError(f"unknown maze {name!r}; declared: {', '.join(m.name for m in MAZES)}")


# ---------------------------------------------------------------- envs


@cache
def _layout_env_class(loco: str, layout: tuple[tuple[int, ...], ...], eval_cells: tuple[tuple[Ij, Ij], ...]) -> type:
    """OGBench's maze class of `loco` with `layout` swapped in before the XML is built, and `eval_cells` its tasks."""
    from ogbench.locomaze.maze import make_maze_env

    base = type(make_maze_env(loco, "maze", maze_type="giant"))

    class LayoutMaze(base):  # type: ignore[misc, valid-type]
        def update_tree(self, tree: Any) -> None:
            self.maze_map = np.array(layout, dtype=np.int64)
            super().update_tree(tree)

        def set_tasks(self) -> None:
            self.task_infos = [
                dict(task_name=f"task{k + 1}", init_ij=a, init_xy=self.ij_to_xy(a), goal_ij=b, goal_xy=self.ij_to_xy(b))
                for k, (a, b) in enumerate(eval_cells)
            ]

    return LayoutMaze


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


Controller = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (observation, oracle direction) -> action


@cache
def _shipped_ant_expert() -> Any:
    from suites.ant_expert import ExpertPolicy  # here, not at the top: it imports jax, which the point mass never needs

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


def _generate_episodes(args: tuple[str, str, LocoMaze, str, int, list[int], int, float]) -> dict[str, np.ndarray]:
    """Roll out episodes `episodes` of `task` (one worker's share); deterministic per episode. The maze's
    declaration travels with the job, so a worker process builds the maze its parent was given."""
    task, loco, maze, kind, seed, episodes, steps, noise = args
    env = maze.env(loco, terminate_at_goal=False)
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
    spool: Path | None = None,
) -> dict[str, np.ndarray]:
    """OGBench-format arrays (observations, actions, terminals, qpos, qvel) for `task`, of the maze named `maze`
    (`spool`: see generation.run_episode_jobs).

    Deterministic given (task, size, seed): each episode has its own seed, so the result does not
    depend on the number of worker processes.
    """
    num_episodes, steps = size
    noise = ACTION_NOISE[loco] if noise is None else noise
    workers = generation.worker_count(workers)
    declared = maze_named(maze)
    jobs = [
        (task, loco, declared, kind, seed, episodes, steps, noise)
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
        spool=spool,
    )


# ---------------------------------------------------------------- evaluation


def eval_tasks(count: int = NUM_EVAL_TASKS) -> tuple[EvalTask, ...]:
    """A maze's evaluation tasks (the env's `task_infos`; OGBench's 5), chosen through reset's `task_id` option."""
    return tuple(EvalTask(f"task{k}", {"task_id": k}) for k in range(1, count + 1))


def seeded_reset(env: Any, seed: int, options: dict[str, Any]) -> tuple[np.ndarray, dict[str, Any]]:
    """Reset an OGBench maze env so that the episode depends on `seed` alone."""
    np.random.seed(seed % (2**31))  # OGBench's start/goal noise uses np.random
    env.action_space.seed(seed)  # the random steps before the goal observation is taken
    return env.reset(seed=seed, options=options)


class LocoMazeEvalEnv:
    """EvalEnv over the maze named `maze`: the goal fed to the agent is the env's goal observation."""

    def __init__(self, loco: str, maze: str) -> None:
        declared = maze_named(maze)
        self.env = declared.env(loco, terminate_at_goal=True)
        self.max_episode_steps = declared.episode_limit
        self.maze = maze

    def reset(self, task: EvalTask, seed: int) -> tuple[np.ndarray, np.ndarray]:
        ob, info = seeded_reset(self.env, seed, task.options)
        return ob.astype(np.float32), np.asarray(info["goal"], np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        ob, _, terminated, truncated, info = self.env.step(np.clip(action, -1.0, 1.0))
        return ob.astype(np.float32), float(info["success"]), bool(terminated or truncated)


# ---------------------------------------------------------------- a family of generated tasks


class MazeTaskFamily:
    """What every family of maze tasks has, given its `_index()` (task -> (maze, kind)): the task names,
    membership, the budgets of the mazes beyond medium, and a task's (maze, kind)."""

    def _index(self) -> dict[str, tuple[str, str]]:
        raise NotImplementedError

    @property
    def tasks(self) -> tuple[str, ...]:
        return tuple(self._index())

    def owns(self, task: str) -> bool:
        return task in self._index()

    def beyond_medium(self, train_steps: int, eval_every: int) -> dict[str, tuple[int, int]]:
        """`Profile.task_budgets` giving every task of the mazes larger than medium this budget."""
        return {t: (train_steps, eval_every) for t, (maze, _) in self._index().items() if maze != "medium"}

    def parse(self, task: str) -> tuple[str, str]:
        """(maze, kind) of `task`."""
        if not self.owns(task):
            raise HarnessError(f"unknown task {task!r}; valid choices: {', '.join(self.tasks)}")
        return self._index()[task]


@dataclass(frozen=True)
class GeneratedMazes(MazeTaskFamily):
    """The generated tasks `{prefix}-{maze}-{kind}` of one locomotion agent in every declared maze (MAZES, read
    when asked): data, envs, evaluation, the mazes' settings rows.

    Datasets are generated on first use and cached under $HARNESS_HOME/data/<directory>/ (written
    atomically, with the OGBench-format npz beside the harness one); a damaged cached file is
    named in one line and generated again.
    """

    loco: str
    prefix: str
    directory: str
    goal_dims: tuple[int, ...] | None  # point: its xy (the whole observation); ant: None (full-state goals)

    def _index(self) -> dict[str, tuple[str, str]]:
        """task -> (maze, kind), in the order of MAZES and DATASET_TYPES."""
        return {f"{self.prefix}-{m.name}-{k}": (m.name, k) for m in MAZES for k in DATASET_TYPES}

    def settings(self) -> SettingsTable:
        """The rows each task takes from its maze: PROTOCOL_SETTINGS, then its declaration's `settings`."""
        return tuple(
            (task, family, fields)
            for task, (maze, _) in self._index().items()
            for pattern, family, fields in (*PROTOCOL_SETTINGS, *maze_named(maze).settings)
            if fnmatch(task, pattern)
        )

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
        spool: Path | None = None,
    ) -> dict[str, np.ndarray]:
        maze, kind = self.parse(task)
        return generate_arrays(
            task,
            self.loco,
            maze,
            kind,
            size or maze_named(maze).dataset_size(kind, profile),
            seed=seed,
            workers=workers,
            noise=noise,
            progress=progress,
            label=f" [{profile}]",
            spool=spool,
        )

    def generate(self, task: str, profile: str, seed: int = 0, workers: int | None = None) -> GoalDataset:
        """Generate (or reuse the cached) dataset."""
        return generation.cached_dataset(
            self.dataset_path(task, profile, seed),
            self.meta(task, profile, seed),
            self.goal_dims,
            lambda spool: {"": self.arrays(task, profile, seed=seed, workers=workers, spool=spool)},
        )

    def meta(self, task: str, profile: str, seed: int) -> dict[str, Any]:
        maze, kind = self.parse(task)
        declared = maze_named(maze)
        return {
            "task": task,
            "profile": profile,
            "seed": seed,
            "maze": maze,
            "kind": kind,
            "loco": self.loco,
            **Maze(declared.walls(self.loco), declared.unit, MAZE_OFFSET).as_meta(),
        }

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        maze, _ = self.parse(task)
        return eval_tasks(maze_named(maze).num_eval_tasks)

    def make_env(self, task: str) -> LocoMazeEvalEnv:
        maze, _ = self.parse(task)
        return LocoMazeEvalEnv(self.loco, maze)


def oracle_success_rate(loco: str, maze: str, act: Controller, episodes_per_task: int = 10, seed: int = 0) -> float:
    """Share of noiseless oracle-driven episodes (the maze's evaluation tasks) that reach their goal:
    the quality gate of a data-collection controller. The oracle leads to the goal itself in its last
    cell (`oracle_direction(final_goal=True)`), so a failure is the controller's (a fall, a wall)."""
    env = LocoMazeEvalEnv(loco, maze)
    oracle = MazeOracle(env.env.maze_map)
    successes = []
    for task in eval_tasks(env.env.num_tasks):
        for episode in range(episodes_per_task):
            ob, _ = env.reset(task, seed + 1000 * task.options["task_id"] + episode)
            success = 0.0
            for _ in range(env.max_episode_steps):
                ob, success, done = env.step(act(ob, oracle_direction(env.env, oracle, final_goal=True)))
                if done:
                    break
            successes.append(success)
    return float(np.mean(successes))
