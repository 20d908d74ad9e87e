"""D4RL's antmaze protocol: its cell-to-point conversion, goal and reset sampling (shared by the D4RL tasks'
evaluation in suites/antmaze.py), and the tasks `antmaze-{medium,large,ultra}-{diverse,play}-gen`: data made
here by that protocol, written as D4RL HDF5 files and read back by the loader of D4RL's own files.

The `-gen` suffix keeps them apart from the paper's D4RL files (`antmaze-{maze}-{kind}`, placed by the user):
their rows and manifests name the generated task, never D4RL's.

Sources (D4RL frame: the centre of maze cell (i, j) is (s*j - tx, s*i - ty), s = 4, the origin at the reset
cell R's centre; every map here has R at (1, 1), so this is OGBench's frame too):
- Farama-Foundation/D4RL `d4rl/locomotion/maze_env.py` (medium, large): `_rowcol_to_xy` is the cell's centre,
  plus U(0, s/4) per axis with `add_random_noise`; `goal_sampler` adds U(0, 0.5) * s/4 per axis to a noisy
  `_rowcol_to_xy` and clips at 0; `_get_reset_location` adds U(0, 0.5) * s/2 per axis to the noiseless point,
  clipped at 0.
- ZhengyaoJiang/d4rl (TAP's fork, which made antmaze-ultra; commit d3a2d37) and HIQL's `d4rl_ext`
  (seohongpark/HIQL `d4rl_ext/locomotion/maze_env.py`, which evaluates antmaze-ultra): the same functions with
  `_rowcol_to_xy` shifted by -s/8 per axis, once on the point and once more with the noise. Its ultra
  evaluation goal, cell (10, 14) at (52, 36), is therefore drawn from x in [51, 52.5], y in [35, 36.5] (D4RL's
  unshifted sampler would draw it from [52, 53.5] x [36, 37.5], about 1 m per axis away).

Generation, step by step as Farama-Foundation/D4RL `scripts/generation/generate_ant_maze_datasets.py` (with
`--noisy --multi_start`) and `d4rl/locomotion/{maze_env,ant,goal_reaching_env}.py` make the antmaze files
(ultra: ZhengyaoJiang/d4rl, the same script with `--maze ultra` and its maps), in OGBench's ant env
(`ogbench/locomaze/ant.py` + `assets/ant.xml`: D4RL's physics, timestep 0.02, frame skip 5, gear 30) built on
D4RL's data maps (`DATA_MAPS`: BIG_MAZE, HARDEST_MAZE, ULTRA_MAZE; the walls of medium and large are
OGBench's medium and large):
- the ant is led by a waypoint recomputed every step (`create_navigation_policy`): the next cell on a
  shortest path over maze cells (`_get_best_next_rowcol`; here suites/maze_oracle.py's BFS tables) from the
  ant's cell (`_xy_to_rowcol`, with its rounding, `ROWCOL_ROUNDING`) to the goal's; the waypoint is that
  cell's noisy `_rowcol_to_xy` (fresh noise every step), or the goal itself once the next cell is the goal's.
  The controller is the shipped ant expert (suites/ant_expert.py, run as suites/locomaze.py runs it) on the
  27 proprioceptive dims and the unit direction to the waypoint (D4RL's expert took the direction scaled
  to norm 10; ours was trained on unit directions);
- action noise N(0, 0.2^2), clipped to [-1, 1] (`--noisy`);
- an episode is 1001 rows (`ts >= max_episode_steps` with 1000 marks the 1001st row's `timeouts`), and the
  only reset is at the timeout: the ant in a uniformly chosen free cell that is not a G cell
  (`_get_reset_location`), qpos noise U(+-0.1) and qvel noise 0.1 N(0, 1) (`reset_model`, which OGBench's ant
  shares); a new goal each episode (`set_target_goal`), `goal_xy` in a cell chosen by kind (below);
- rows: observations qpos[:15] + qvel[:14] (29-D, the state before the action), actions, `infos/goal` (the
  episode's goal), `infos/qpos` / `infos/qvel` (the physics state the script reads after `env.step`, i.e.
  of the next row, as in D4RL's files), then `rewards` and `terminals` relabelled by
  `relabel_antmaze_rewards.py --relabel_type sparse`: row t is 1 iff the next row's xy lies within 0.5 of
  the evaluation goal (one draw of the evaluation env's `target_goal`, kept in the file's attrs), the last
  row 0. So terminals mark "near the evaluation goal", not episode ends (`load_d4rl_hdf5` ends episodes at
  `timeouts`).

Diverse against play. D4RL's `locomotion/__init__.py` ties every `-diverse` file to
`..._multistart_True_multigoal_True_...hdf5` and every `-play` file to `..._multistart_True_multigoal_False_...`
(HIQL's d4rl_ext the same for ultra), but the public script parses `--multigoal` and never reads it, while its
maps carry G cells, so the script alone makes only one kind. The D4RL paper describes play as the ant
commanded to hand-picked locations and diverse as commanded to random goals; the reading that fits both is
taken here: play = goals from the map's G cells (`goal_sampler` as written), diverse = goals from every free
cell (`goal_sampler`'s branch for a map without G cells). Starts are multistart in both (the file names).

Deviations, each where the source cannot be followed or leaves a choice: the ant's cell (D4RL's
`_xy_to_rowcol`, its rounding kept) is clamped to the map (ULTRA_MAZE has two free cells in its outer row,
(11, 7) and (11, 9), through which an ant can leave the map, where D4RL's BFS would raise); BFS ties are
broken by suites/maze_oracle.py's distances in D4RL's neighbour order, not by D4RL's frontier order; the
episode seeds are ours (suites/generation.py), so the files are not D4RL's bits; the expert is ours.

Evaluation (HIQL's, as the paper's baselines ran it): OGBench's ant env in the evaluation map's walls
(D4RL's *_TEST maps: medium and large as above, ultra the closed ULTRA_MAZE_TEST of
suites/data/antmaze-ultra-layout.json), start cell (1, 1) with the qpos noise U(+-0.1) (the eval envs'
`non_zero_reset=False`), goal cell (6, 6) / (7, 9) / (10, 14) at `goal_xy` drawn per episode (D4RL's v2
envs' `v2_resets`; HIQL's ultra envs draw it once per env), success within 0.5, 1000 steps (ultra 2000).
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from harness.data.dataset import GoalDataset
from harness.data.loaders import load_d4rl_hdf5
from harness.data.maze import Maze
from harness.errors import DatasetError
from harness.paths import atomic_path, data_dir
from harness.suite import EvalTask
from suites import generation, locomaze
from suites.maze_oracle import MazeOracle

SCALING = 4.0  # maze_size_scaling of every D4RL antmaze
TAP_SHIFT = -SCALING / 8  # ZhengyaoJiang/d4rl's and HIQL d4rl_ext's `_rowcol_to_xy`: "- 0.125*self._maze_size_scaling"
# The conversion each maze's data and evaluation used: D4RL's own (medium, large), TAP's shifted one (ultra).
CELL_SHIFT = {"medium": 0.0, "large": 0.0, "ultra": TAP_SHIFT}


def rowcol_to_xy(
    centre: Sequence[float], shift: float, rng: np.random.Generator | None = None, scaling: float = SCALING
) -> np.ndarray:
    """`_rowcol_to_xy` from a cell's centre: the centre + `shift`; with `rng` (add_random_noise), plus
    U(0, s/4) + `shift` per axis."""
    xy = np.asarray(centre, dtype=np.float64) + shift
    if rng is not None:
        xy = xy + rng.uniform(0.0, 0.25 * scaling, 2) + shift
    return xy


def goal_xy(centre: Sequence[float], shift: float, rng: np.random.Generator, scaling: float = SCALING) -> np.ndarray:
    """`goal_sampler`'s point in a chosen cell: a noisy `_rowcol_to_xy` plus U(0, 0.5) * s/4 per axis, clipped at 0."""
    noisy = rowcol_to_xy(centre, shift, rng, scaling)
    return np.maximum(noisy + rng.uniform(0.0, 0.5, 2) * 0.25 * scaling, 0.0)


def reset_xy(centre: Sequence[float], shift: float, rng: np.random.Generator, scaling: float = SCALING) -> np.ndarray:
    """`_get_reset_location`'s point in a chosen cell: the noiseless `_rowcol_to_xy` plus U(0, 0.5) * s/2 per
    axis, clipped at 0."""
    return np.maximum(rowcol_to_xy(centre, shift) + rng.uniform(0.0, 0.5, 2) * 0.5 * scaling, 0.0)


# ---------------------------------------------------------------- D4RL's maps (d4rl/locomotion/maze_env.py)

R, G = "R", "G"  # D4RL's RESET and GOAL cells
# Data maps: BIG_MAZE and HARDEST_MAZE (Farama-Foundation/D4RL), ULTRA_MAZE (ZhengyaoJiang/d4rl; HIQL's d4rl_ext).
DATA_MAPS: dict[str, tuple[tuple[int | str, ...], ...]] = {
    "medium": (
        (1, 1, 1, 1, 1, 1, 1, 1),
        (1, R, 0, 1, 1, 0, 0, 1),
        (1, 0, 0, 1, 0, 0, G, 1),
        (1, 1, 0, 0, 0, 1, 1, 1),
        (1, 0, 0, 1, 0, 0, 0, 1),
        (1, G, 1, 0, 0, 1, 0, 1),
        (1, 0, 0, 0, 1, G, 0, 1),
        (1, 1, 1, 1, 1, 1, 1, 1),
    ),
    "large": (
        (1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1),
        (1, R, 0, 0, 0, 1, G, 0, 0, 0, 0, 1),
        (1, 0, 1, 1, 0, 1, 0, 1, 0, 1, 0, 1),
        (1, 0, 0, 0, 0, G, 0, 1, 0, 0, G, 1),
        (1, 0, 1, 1, 1, 1, 0, 1, 1, 1, 0, 1),
        (1, 0, G, 1, 0, 1, 0, 0, 0, 0, 0, 1),
        (1, 1, 0, 1, 0, 1, 0, 1, 0, 1, 1, 1),
        (1, 0, 0, 1, G, 0, G, 1, 0, G, 0, 1),
        (1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1),
    ),
    "ultra": (
        (1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1),
        (1, R, 0, 0, G, 0, 0, 0, 1, 0, 0, G, 0, 0, G, 1),
        (1, 0, 1, 1, 1, G, 1, 0, 1, G, 1, 1, 0, 1, 0, 1),
        (1, 0, 1, 1, 1, 0, 1, G, 0, 0, 0, 1, 0, 1, 0, 1),
        (1, 0, 0, G, 1, 0, 1, 1, 0, 1, 1, 1, G, 1, 0, 1),
        (1, G, 1, 0, 0, 0, 1, G, 0, 0, G, 0, 0, 0, G, 1),
        (1, 0, 0, 0, 1, G, 0, 0, 1, 0, 1, 1, 1, 0, 1, 1),
        (1, 0, 1, G, 1, 1, 1, 0, 1, 0, 0, G, 1, 0, 1, 1),
        (1, G, 0, 0, 0, 0, 0, G, 1, 0, 1, 0, 0, G, 0, 1),
        (1, 1, 0, 1, 1, G, 1, 0, 0, 0, 1, 1, 1, 1, 0, 1),
        (1, 1, 0, 1, 0, 0, 1, 0, 1, G, 0, 0, 0, 0, G, 1),
        (1, 1, 1, 1, 1, 1, 1, 0, 1, 0, 1, 1, 1, 1, 1, 1),
    ),
}
MAZES = tuple(DATA_MAPS)
KINDS = ("diverse", "play")
R_CELL = (1, 1)  # every map's reset cell: the origin of the D4RL frame and the evaluation start
EVAL_GOAL_CELLS = {"medium": (6, 6), "large": (7, 9), "ultra": (10, 14)}  # the *_TEST maps' G cells
EPISODE_LIMITS = {"medium": 1000, "large": 1000, "ultra": 2000}  # the registered envs' max_episode_steps
# `_xy_to_rowcol`: row = int((y + ty) / s + r): D4RL's `int(1 + y / s)` (r = 0), TAP's `+ 0.25 * size_scaling`.
ROWCOL_ROUNDING = {"medium": 0.0, "large": 0.0, "ultra": 0.25}
SUCCESS_RADIUS = 0.5  # goal_reaching_env.py and relabel_antmaze_rewards.py: within 0.5
EPISODE_ROWS = 1001  # max_episode_steps 1000: rows ts = 0..1000, `timeouts` on the last
# (episodes, rows per episode) per profile: D4RL's 1e6 samples as 999 whole episodes; smoke: tests only.
SIZES = {"paper": (999, EPISODE_ROWS), "cpu": (999, EPISODE_ROWS), "smoke": (8, 101)}
D4RL_NEIGHBOURS = ((0, -1), (0, 1), (1, 0), (-1, 0))  # `_get_best_next_rowcol`'s left, right, down, up

Ij = tuple[int, int]
MazeMap = tuple[tuple[int | str, ...], ...]


def walls(maze_map: MazeMap) -> tuple[tuple[int, ...], ...]:
    """1 on walls, 0 on free cells (R and G are free)."""
    return tuple(tuple(1 if c == 1 else 0 for c in row) for row in maze_map)


def _cells(maze_map: MazeMap, marks: tuple[int | str, ...]) -> list[Ij]:
    return [(i, j) for i, row in enumerate(maze_map) for j, c in enumerate(row) if c in marks]


def goal_cells(maze_map: MazeMap, kind: str) -> list[Ij]:
    """Where `goal_sampler` draws a goal cell: play, the map's G cells; diverse, every free cell (0, R, G)."""
    return _cells(maze_map, (G,)) if kind == "play" else _cells(maze_map, (0, R, G))


def reset_cells(maze_map: MazeMap) -> list[Ij]:
    """Where `_get_reset_location` draws the start cell, uniformly: free cells, G cells excluded."""
    return _cells(maze_map, (0, R))


def cell_centre(ij: Ij, scaling: float = SCALING) -> np.ndarray:
    """The centre of cell (i, j) in the D4RL frame with R at (1, 1): (s*(j - 1), s*(i - 1)), OGBench's `ij_to_xy`."""
    return np.array([scaling * (ij[1] - R_CELL[1]), scaling * (ij[0] - R_CELL[0])], dtype=np.float64)


def xy_to_rowcol(xy: Sequence[float], rounding: float, shape: tuple[int, int], scaling: float = SCALING) -> Ij:
    """`_xy_to_rowcol`: xy clipped at 1e-4, then int((xy + t) / s + rounding) per axis; clamped to the map
    (ULTRA_MAZE's open outer cells let the ant leave it)."""
    x, y = (max(float(v), 1e-4) for v in xy[:2])
    i = int((y + scaling * R_CELL[0]) / scaling + rounding)
    j = int((x + scaling * R_CELL[1]) / scaling + rounding)
    return min(i, shape[0] - 1), min(j, shape[1] - 1)


def next_cell(oracle: MazeOracle, here: Ij, target: Ij) -> Ij:
    """`_get_best_next_rowcol`: the target itself from there, else the free neighbour of `here` nearest to the
    target by BFS (`here` may be a wall cell: `_xy_to_rowcol`'s rounding puts the ant in one), else the target."""
    if here == target:
        return target
    rows, cols = oracle.maze_map.shape
    best, best_distance = target, None
    for di, dj in D4RL_NEIGHBOURS:
        cell = (here[0] + di, here[1] + dj)
        if 0 <= cell[0] < rows and 0 <= cell[1] < cols and oracle.maze_map[cell] == 0:
            distance = oracle.distance(cell, target)
            if distance >= 0 and (best_distance is None or distance < best_distance):
                best, best_distance = cell, distance
    return best


def waypoint(xy: np.ndarray, goal: np.ndarray, oracle: MazeOracle, maze: str, rng: np.random.Generator) -> np.ndarray:
    """`create_navigation_policy`'s waypoint: the next cell's noisy `_rowcol_to_xy`, or the goal itself when the
    next cell is the goal's."""
    shape = oracle.maze_map.shape
    target = xy_to_rowcol(goal, ROWCOL_ROUNDING[maze], shape)
    cell = next_cell(oracle, xy_to_rowcol(xy, ROWCOL_ROUNDING[maze], shape), target)
    return (
        np.asarray(goal, dtype=np.float64) if cell == target else rowcol_to_xy(cell_centre(cell), CELL_SHIFT[maze], rng)
    )


def relabel(observations: np.ndarray, evaluation_goal: np.ndarray) -> np.ndarray:
    """relabel_antmaze_rewards.py (sparse): row t is 1 iff row t + 1's xy is within 0.5 of the evaluation goal; the
    last row 0. The file's `rewards` and `terminals` both."""
    near = np.linalg.norm(observations[1:, :2] - evaluation_goal, axis=1) <= SUCCESS_RADIUS
    return np.concatenate([near, [False]])


# ---------------------------------------------------------------- envs (OGBench's ant on D4RL's maps)

EVAL_WALLS = {"medium": walls(DATA_MAPS["medium"]), "large": walls(DATA_MAPS["large"]), "ultra": locomaze.ULTRA_WALLS}


def data_maze(maze: str) -> locomaze.LocoMaze:
    """The data map's walls as a maze declaration (OGBench's ant env on them; its one task: the evaluation's)."""
    cells = ((R_CELL, EVAL_GOAL_CELLS[maze]),)
    return locomaze.LocoMaze(f"d4rl-{maze}", EPISODE_LIMITS[maze], layout=walls(DATA_MAPS[maze]), eval_cells=cells)


def eval_maze(maze: str) -> locomaze.LocoMaze:
    """The evaluation map's walls (D4RL's *_TEST maps) as a maze declaration."""
    cells = ((R_CELL, EVAL_GOAL_CELLS[maze]),)
    return locomaze.LocoMaze(f"d4rl-{maze}-test", EPISODE_LIMITS[maze], layout=EVAL_WALLS[maze], eval_cells=cells)


ACTION_DIM = 8  # the ant's actuators


def _unit(vector: np.ndarray) -> np.ndarray:
    return vector / (np.linalg.norm(vector) + 1e-6)


def _reset(env: Any, seed: int, start: Ij, goal_cell: Ij, start_xy: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Reset OGBench's ant (its `reset_model`: qpos U(+-0.1), qvel 0.1 N(0, 1), as D4RL's), then put it at
    `start_xy` with the goal at `goal`; the observation."""
    locomaze.seeded_reset(env, seed, dict(task_info=dict(init_ij=start, goal_ij=goal_cell)))
    env.set_xy(start_xy)
    env.set_goal(goal_xy=goal)
    return env.get_ob()


def expert_action(
    act: locomaze.Controller,
    ob: np.ndarray,
    goal: np.ndarray,
    oracle: MazeOracle,
    maze: str,
    rng: np.random.Generator,
    noise: float,
) -> np.ndarray:
    """`create_navigation_policy` + `--noisy`: the expert's action toward this step's waypoint, plus N(0, noise^2),
    clipped to [-1, 1] (noise 0: the noiseless expert of the gate)."""
    direction = _unit(waypoint(ob[:2], goal, oracle, maze, rng) - ob[:2])
    return np.clip(act(ob, direction) + rng.normal(0.0, noise, ACTION_DIM), -1.0, 1.0)


def _episodes(job: tuple[str, str, str, int, list[int], int, float]) -> dict[str, np.ndarray]:
    """Episodes `episodes` of `task` (one worker's share), each from its own seed: generate_ant_maze_datasets.py's
    loop between two timeouts. `terminals` is a placeholder (all False) until `relabel`."""
    task, maze, kind, seed, episodes, rows, noise = job
    data_map = DATA_MAPS[maze]
    env = data_maze(maze).env("ant", terminate_at_goal=False)
    oracle = MazeOracle(np.array(walls(data_map)))
    act = locomaze.controller("ant")
    starts, goals = reset_cells(data_map), goal_cells(data_map, kind)
    out: dict[str, list[np.ndarray]] = {k: [] for k in ("observations", "actions", "infos/goal", "infos/qpos")}
    out["infos/qvel"] = []
    for ep in episodes:
        rng = np.random.default_rng(generation.episode_seed(task, seed, ep))
        start, goal_cell = starts[rng.integers(len(starts))], goals[rng.integers(len(goals))]
        goal = goal_xy(cell_centre(goal_cell), CELL_SHIFT[maze], rng)
        start_xy = reset_xy(cell_centre(start), CELL_SHIFT[maze], rng)
        ob = _reset(env, int(rng.integers(2**31)), start, goal_cell, start_xy, goal)
        for _ in range(rows):
            action = expert_action(act, ob, goal, oracle, maze, rng, noise)
            next_ob, _, _, _, info = env.step(action)
            for key, value in zip(out, (ob, action, goal, info["qpos"], info["qvel"])):
                out[key].append(np.asarray(value, dtype=np.float32))
            ob = next_ob
    arrays = {k: np.stack(v) for k, v in out.items()}
    n = len(arrays["observations"])
    arrays["timeouts"] = (np.arange(n) % rows) == rows - 1
    arrays["terminals"] = np.zeros(n, dtype=bool)
    return arrays


def evaluation_goal(task: str, maze: str, seed: int) -> np.ndarray:
    """The one draw of the evaluation env's `target_goal` that relabel_antmaze_rewards.py relabels against."""
    rng = np.random.default_rng(generation.episode_seed(task, seed, -1))
    return goal_xy(cell_centre(EVAL_GOAL_CELLS[maze]), CELL_SHIFT[maze], rng)


def write_d4rl_hdf5(path: Path, arrays: dict[str, np.ndarray], attrs: dict[str, Any]) -> Path:
    """A D4RL HDF5 file (its keys, gzip as D4RL's script writes them), atomically."""
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        for key, value in arrays.items():
            f.create_dataset(key, data=value, compression="gzip")
        f.attrs.update(attrs)
    return path


def make_file(
    path: Path,
    task: str,
    maze: str,
    kind: str,
    size: tuple[int, int],
    seed: int = 0,
    workers: int | None = None,
    progress: bool = True,
) -> Path:
    """Generate `task`'s data (`size`: episodes, rows per episode) and write them at `path` in D4RL's layout."""
    num_episodes, rows = size
    workers = generation.worker_count(workers)
    noise = locomaze.ACTION_NOISE["ant"]
    jobs = [(task, maze, kind, seed, e, rows, noise) for e in generation.episode_chunks(num_episodes, workers)]
    spool = path.with_name(f"{path.stem}-partial")
    arrays = generation.run_episode_jobs(
        _episodes,
        jobs,
        num_episodes * rows,
        f"generate {task}",
        workers,
        progress,
        initializer=locomaze._single_threaded_worker,
        spool=spool,
    )
    goal = evaluation_goal(task, maze, seed)
    near = relabel(arrays["observations"], goal)
    arrays.update(rewards=near.astype(np.float32), terminals=near)
    attrs = {"task": task, "protocol": "D4RL antmaze, generated here (suites/d4rl_protocol.py)", "seed": seed}
    return write_d4rl_hdf5(path, arrays, {**attrs, "evaluation_goal": goal})


class D4RLProtocolEvalEnv:
    """EvalEnv: HIQL's evaluation of D4RL's antmaze (see the module docstring) in OGBench's ant env."""

    def __init__(self, maze: str) -> None:
        self.maze = maze
        self.env = eval_maze(maze).env("ant", terminate_at_goal=True)
        self.max_episode_steps = EPISODE_LIMITS[maze]

    def reset(self, task: EvalTask, seed: int) -> tuple[np.ndarray, np.ndarray]:
        rng = np.random.default_rng(seed)
        goal_cell = EVAL_GOAL_CELLS[self.maze]
        goal = goal_xy(cell_centre(goal_cell), CELL_SHIFT[self.maze], rng)
        start_xy = cell_centre(R_CELL) + rng.uniform(-0.1, 0.1, 2)  # non_zero_reset=False: init_qpos + U(+-0.1)
        ob = _reset(self.env, seed, R_CELL, goal_cell, start_xy, goal).astype(np.float32)
        target = ob.copy()  # the goal fed to the agent: as the D4RL tasks' (suites/antmaze.py)
        target[:2] = goal
        return ob, target

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        ob, _, terminated, truncated, info = self.env.step(np.clip(action, -1.0, 1.0))
        return ob.astype(np.float32), float(info["success"]), bool(terminated or truncated)


# ---------------------------------------------------------------- the generated tasks


@dataclass(frozen=True)
class GeneratedD4RL(locomaze.MazeTaskFamily):
    """The tasks `antmaze-{maze}-{kind}-gen`: D4RL-protocol data generated on first use and cached as D4RL HDF5
    under $HARNESS_HOME/data/antmaze-d4rl-gen/, read back by `load_d4rl_hdf5`; a damaged cached file is
    named in one line and generated again."""

    directory: str = "antmaze-d4rl-gen"
    suffix: str = "-gen"

    def _index(self) -> dict[str, tuple[str, str]]:
        return {f"antmaze-{m}-{k}{self.suffix}": (m, k) for m in MAZES for k in KINDS}

    def d4rl_task(self, task: str) -> str:
        """The D4RL task `task` stands for (whose per-task settings it takes)."""
        return task.removesuffix(self.suffix)

    def dataset_path(self, task: str, profile: str, seed: int = 0, size: tuple[int, int] | None = None) -> Path:
        self.parse(task)
        sized = f"-{size[0]}x{size[1]}" if size else ""
        return data_dir() / self.directory / f"{task}-{profile}-seed{seed}{sized}.hdf5"

    def generate(
        self,
        task: str,
        profile: str,
        seed: int = 0,
        workers: int | None = None,
        size: tuple[int, int] | None = None,
        progress: bool = True,
    ) -> GoalDataset:
        """The cached file's dataset, else generate it (`size`: (episodes, rows per episode), default the profile's)."""
        maze, kind = self.parse(task)
        path = self.dataset_path(task, profile, seed, size)
        if path.exists():
            try:
                return self._load(path, task, profile, seed)
            except DatasetError as exc:  # a file we generated: make it again
                print(f"harness: {exc}; regenerating it", file=sys.stderr)
                path.unlink()
        make_file(path, task, maze, kind, size or SIZES[profile], seed, workers, progress)
        return self._load(path, task, profile, seed)

    def _load(self, path: Path, task: str, profile: str, seed: int) -> GoalDataset:
        maze, kind = self.parse(task)
        data = load_d4rl_hdf5(path, hint=f"delete it and run `harness data generate {task}`")
        meta = {
            **data.meta,
            "task": task,
            "profile": profile,
            "seed": seed,
            "maze": maze,
            "kind": kind,
            "loco": "ant",
            "data": f"generated here by D4RL's protocol (not D4RL's file for {self.d4rl_task(task)})",
            **Maze(np.array(walls(DATA_MAPS[maze])), SCALING, SCALING * R_CELL[0]).as_meta(),
        }
        return dataclasses.replace(data, meta=meta)

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        self.parse(task)
        return (EvalTask("d4rl-goal"),)

    def make_env(self, task: str) -> D4RLProtocolEvalEnv:
        maze, _ = self.parse(task)
        return D4RLProtocolEvalEnv(maze)


# ---------------------------------------------------------------- the expert's gate on D4RL's maps


def oracle_led_episodes(maze: str, episodes: int = 50, seed: int = 0) -> list[dict[str, float]]:
    """The expert's quality gate on `maze` (reports/antmaze-expert.md's, on D4RL's maps): noiseless episodes of the
    evaluation task (start (1, 1), the evaluation goal drawn per episode, the episode limit), led by the data
    protocol's waypoints over the evaluation map. Per episode: success, steps, final distance to the goal and the
    torso's lowest height (below ~0.3 the ant has flipped)."""
    env = D4RLProtocolEvalEnv(maze)
    oracle = MazeOracle(np.array(EVAL_WALLS[maze]))
    act = locomaze.controller("ant")
    records = []
    for episode in range(episodes):
        rng = np.random.default_rng(seed + episode)
        ob, target = env.reset(EvalTask("d4rl-goal"), seed + episode)
        goal, success, lowest, steps, done = target[:2].astype(np.float64), 0.0, float(ob[2]), 0, False
        while not done and steps < env.max_episode_steps:
            ob, success, done = env.step(expert_action(act, ob, goal, oracle, maze, rng, 0.0))
            lowest, steps = min(lowest, float(ob[2])), steps + 1
        distance = float(np.linalg.norm(ob[:2] - goal))
        records.append(dict(success=success, steps=steps, final_distance=distance, lowest_z=lowest))
    return records
