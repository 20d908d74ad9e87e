"""AntMaze: the paper's D4RL tasks where their files are placed, and OGBench-protocol tasks generated here.

Generated (work on a fresh machine, no download): antmaze-{medium,large,giant,ultra}-{navigate,stitch},
OGBench's locomaze protocol (suites/locomaze.py) with the ant expert trained here
(datagen/ant_expert_sac.py; shipped in suites/data/ant_expert.npz, run by suites/ant_expert.py):
29-dim observations (xy, z, orientation, 8 joints, 14 velocities), full-observation goals, OGBench's 5
evaluation tasks, success within 0.5. A run without `--tasks` uses the D4RL tasks whose files are
present, else the generated ones (`default_tasks`), and says which in its first line.

D4RL: antmaze-{medium,large}-{diverse,play} (Minari) and antmaze-ultra-{diverse,play} (D4RL HDF5).

D4RL's protocol, generated here: antmaze-{medium,large,ultra}-{diverse,play}-gen (suites/d4rl_protocol.py), D4RL's
generator with the shipped ant expert in OGBench's ant env (D4RL's physics) on D4RL's maps, written as D4RL HDF5
files and read back by `load_d4rl_hdf5`; evaluated as HIQL evaluates the D4RL tasks. The `-gen` name is what keeps
their rows apart from rows on D4RL's files, in every table and manifest.

Observations (and goals) are 29-dim, as in the RD-HRL paper and HIQL: the ant's xy followed by the
27-dim proprioceptive observation (z, orientation quaternion, 8 joint angles, 14 velocities). The goal
fed to the agent is a copy of an observation with the goal xy written into dims 0:2 (HIQL writes it
into the dataset's first observation; ours is the episode's reset observation, whose 27
proprioceptive dims are the same standing pose). Success: within 0.5 of the goal xy (D4RL's radius;
gymnasium-robotics itself uses 0.45). Score = success rate x 100. One fixed evaluation task per maze.

medium/large: Minari's regenerated D4RL datasets `D4RL/antmaze/{medium,large}-{diverse,play}-v1`,
collected in gymnasium-robotics (so their xy are in its frame), evaluated on the env their metadata
names (`AntMaze_Medium_Diverse_GR-v4`, `AntMaze_Medium-v4`, `AntMaze_Large_Diverse_GR-v4`,
`AntMaze_Large-v4`) with Minari's evaluation maze map: D4RL's fixed start cell (1, 1) and goal cell
(6, 6) (medium) / (7, 9) (large), continuing_task=True, reset_target=False, 1000 steps.
A user of these Minari files should know that they are not D4RL's data: Minari regenerated them (v1) with
gymnasium-robotics' ant (other physics: timestep 0.01, torques 150*a, not D4RL's 0.02 and 30*a, see
"Dynamics" below), and the names mean the reverse of D4RL's: the `-diverse` data come from the
`*_Diverse_GR` maps, whose 'c' cells (D4RL's R and G cells: medium (1, 1), (2, 6), (5, 1), (6, 5)) are the
only starts and goals, while the `-play` data come from the plain maps, where any free cell is a start and
a goal; D4RL's play data had hand-picked goals and its diverse data random ones (suites/d4rl_protocol.py).
The `-gen` tasks follow D4RL's meaning.

ultra: the TAP/HIQL D4RL-format HDF5 files (names in suites/data/antmaze-ultra-layout.json) placed
under $HARNESS_HOME/data/antmaze-ultra/; episode ends are recomputed from xy jumps (the files'
terminals/timeouts are unreliable for GCRL). Evaluation: a gymnasium-robotics AntMaze built from the
ultra map, 2000 steps, with D4RL's ant parameters, D4RL's start and HIQL's goal sampling (below).

Coordinate frames (ultra). D4RL places the centre of maze cell (i, j) (row i, column j) at
(s*j - tx, s*i - ty), s = 4, where (tx, ty) = (s*j_R, s*i_R) is the reset cell R = (1, 1): the origin
is the centre of the start cell and y grows with the row index (D4RL's own `_xy_to_rowcol` rounds as
if the origin were a cell corner, which is off by half a cell; the walls and the ant follow the
formula above). gymnasium-robotics centres the map and flips rows: cell (i, j) is at
((j + 0.5)*s - W*s/2, L*s/2 - (i + 0.5)*s) for a map of L rows and W columns. Feeding it the D4RL map
as is would mirror the world in y (and the ant's orientation/joint observations with it), so the
ultra env is built from the D4RL map with its rows reversed; then the two frames differ by a pure
translation, env_xy = d4rl_xy + (s/2 - W*s/2 + tx, s/2 - L*s/2 + ty) = d4rl_xy + (-26, -18) for ultra,
and every other observation dim (orientation, joints, world-frame velocities) is unchanged.

Dynamics (ultra). The ultra data were collected with D4RL's ant (MuJoCo timestep 0.02 with frame skip
5, i.e. 0.1 s per action; torques 30*a; contact solimp (0.8, 0.8, 0.01)), not gymnasium's (timestep
0.01, torques 150*a). The ultra env sets those three model parameters at runtime so that the dataset's
actions mean what they meant when they were recorded, and resets like D4RL: the ant at the start
cell's centre with uniform(-0.1, 0.1) noise on qpos and 0.1*N(0, 1) on qvel; the goal drawn per episode
from the episode seed as HIQL's `d4rl_ext` draws it (its `goal_sampler` with TAP's `_rowcol_to_xy`, shifted
by -s/8: the goal cell's centre plus uniform[-1, 0) plus uniform[0, 0.5) per axis, i.e. x in [51, 52.5],
y in [35, 36.5] in the D4RL frame; suites/d4rl_protocol.py, with the sources).
"""

from __future__ import annotations

import dataclasses
import urllib.request
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from harness.data.dataset import GoalDataset, file_digest
from harness.data.maze import Maze
from harness.errors import DatasetError, HarnessError
from harness.paths import atomic_path, data_dir
from harness.suite import EvalTask, Profile, default_score, paper_scale_profiles
from suites import locomaze
from suites.d4rl_protocol import CELL_SHIFT, D4RLProtocolEvalEnv, GeneratedD4RL, goal_xy
from suites.downloads import fetch_minari, minari_location, require_network
from suites.locomaze import ultra_layout
from suites.settings import SettingsTable, resolve_settings

D4RL_MAZES = ("medium", "large", "ultra")  # the D4RL files' mazes, not the generated tasks' (locomaze.MAZES)
D4RL_KINDS = ("diverse", "play")
D4RL_TASKS = tuple(f"antmaze-{m}-{k}" for m in D4RL_MAZES for k in D4RL_KINDS)
GENERATED = locomaze.GeneratedMazes(loco="ant", prefix="antmaze", directory="antmaze", goal_dims=None)
D4RL_GEN = GeneratedD4RL()  # antmaze-{medium,large,ultra}-{diverse,play}-gen: D4RL's protocol, made here
# Per-(task, family) settings (suites/settings.py), applied in order.
# D4RL antmaze-ultra: HIQL's published H = 50 for the whole hierarchical family (RD-HRL's Table 4:
# "other hyperparameters consistent with HIQL", so its pi^h uses HIQL's H), and GC-IQL's ultra
# settings from HIQL's README. The generated antmaze-ultra-{navigate,stitch} share the layout, and H.
# Generated tasks (the only ones whose kinds are navigate / stitch): OGBench's HIQL settings for its
# antmaze datasets (impls/hyperparameters.sh): AWR temperatures 3 / 3, high-level goals half random on
# stitch (none on navigate). RD-HRL's TRE on the ant's x-y (cluster_features="xy"): goals here are full
# states, and K-Means on all 29 dims splits by joint configuration, not by place (reports/reproduction.md,
# the antmaze-medium diagnosis). Then each generated task's maze rows (its declaration in
# suites/locomaze.py: RD-HRL's TRE as on the point mazes, the discount of the giant mazes).
ALGO_SETTINGS: SettingsTable = (
    ("antmaze-ultra-*", "hierarchical", {"waysteps": 50}),
    ("antmaze-ultra-diverse", "gciql", {"discount": 0.995, "expectile": 0.7, "alpha": 1.0}),
    ("antmaze-ultra-play", "gciql", {"discount": 0.995, "expectile": 0.7, "alpha": 1.0}),
    ("antmaze-*-navigate", "hierarchical-awr", {"low_alpha": 3.0, "high_alpha": 3.0}),
    ("antmaze-*-stitch", "hierarchical-awr", {"low_alpha": 3.0, "high_alpha": 3.0}),
    ("antmaze-*-navigate", "hierarchical", {"high_p_randomgoal": 0.0}),
    ("antmaze-*-stitch", "hierarchical", {"high_p_randomgoal": 0.5}),
    ("antmaze-*-navigate", "rdhrl", {"cluster_features": "xy"}),
    ("antmaze-*-stitch", "rdhrl", {"cluster_features": "xy"}),
)

SCALING = 4.0
SUCCESS_RADIUS = 0.5  # D4RL: reward 1 iff ||xy - goal|| <= 0.5
OBS_DIM = 29
MINARI_OBSERVATION_KEYS = ("achieved_goal", "observation")  # xy (2) + proprioception (27)

# Minari dataset -> the gymnasium-robotics env its metadata names (the dataset's env_spec id).
MINARI_IDS = {f"antmaze-{m}-{k}": f"D4RL/antmaze/{m}-{k}-v1" for m in ("medium", "large") for k in D4RL_KINDS}
ENV_IDS = {
    "antmaze-medium-diverse": "AntMaze_Medium_Diverse_GR-v4",
    "antmaze-medium-play": "AntMaze_Medium-v4",
    "antmaze-large-diverse": "AntMaze_Large_Diverse_GR-v4",
    "antmaze-large-play": "AntMaze_Large-v4",
    "antmaze-ultra-diverse": "AntMaze_UMaze-v4",  # entry point only; the ultra map replaces U_MAZE
    "antmaze-ultra-play": "AntMaze_UMaze-v4",
}
# D4RL's fixed evaluation (start, goal) cells, as in Minari's evaluation maze maps (row, column).
D4RL_EVAL_CELLS = {"medium": ((1, 1), (6, 6)), "large": ((1, 1), (7, 9))}
D4RL_EPISODE_STEPS = {"medium": 1000, "large": 1000}

# The ultra files mark episode boundaries unreliably (terminals flag goal hits); HIQL splits episodes
# where consecutive rows are not continuous. Here: an xy jump between consecutive rows larger than this
# (m; well above the ant's displacement in one 0.1 s step, well below a reset's jump) starts an episode.
ULTRA_XY_JUMP = 0.5
ULTRA_URL = "https://github.com/ZhengyaoJiang/d4rl/releases/download/public/{name}"
ULTRA_KIND_TO_DATASET = {"diverse": "antmaze-ultra-diverse-v0", "play": "antmaze-ultra-play-v0"}

# D4RL's ant (d4rl/locomotion/assets/ant.xml + NormalizedBoxEnv), applied to the ultra env.
D4RL_TIMESTEP = 0.02
D4RL_GEAR = 30.0
D4RL_SOLIMP = (0.8, 0.8, 0.01)
D4RL_QPOS_NOISE = 0.1  # uniform(-0.1, 0.1) on every qpos entry at reset
D4RL_QVEL_NOISE = 0.1  # 0.1 * N(0, 1) on every qvel entry at reset


def all_tasks() -> tuple[str, ...]:
    """The D4RL tasks, the D4RL-protocol ones made here, the OGBench-protocol ones (every maze of suites/locomaze.py,
    last, so a maze declared there adds its tasks at the end)."""
    return D4RL_TASKS + D4RL_GEN.tasks + GENERATED.tasks


def parse_task(task: str) -> tuple[str, str]:
    """(D4RL maze, kind) of a D4RL task."""
    parts = task.split("-")
    if len(parts) != 3 or parts[0] != "antmaze" or parts[1] not in D4RL_MAZES or parts[2] not in D4RL_KINDS:
        raise HarnessError(f"unknown task {task!r}; valid choices: {', '.join(all_tasks())}")
    return parts[1], parts[2]


# ---------------------------------------------------------------- the ultra files' download (Minari's: downloads.py)


def fetch_url(url: str, dest: Path, timeout: float = 30.0) -> Path:
    """Download `url` to `dest` atomically, failing within seconds when offline."""
    instructions = f"download {url} by hand and place it at {dest}"
    require_network(url, instructions)
    try:
        with urllib.request.urlopen(url, timeout=timeout) as response, atomic_path(dest) as tmp:
            with open(tmp, "wb") as f:
                while chunk := response.read(1 << 20):
                    f.write(chunk)
    except OSError as exc:
        raise DatasetError(f"downloading {url} failed ({type(exc).__name__}: {exc}); {instructions}") from exc
    return dest


# ---------------------------------------------------------------- mazes and frames


def ultra_d4rl_map() -> list[list[Any]]:
    """The ultra map in D4RL's orientation (row i at y = s*i - ty), with 'R'/'G' start/goal cells."""
    return [list(row) for row in ultra_layout()["maze_map"]]


def _find_cell(maze_map: list[list[Any]], marker: str) -> tuple[int, int]:
    for i, row in enumerate(maze_map):
        for j, cell in enumerate(row):
            if isinstance(cell, str) and cell.lower() == marker.lower():
                return i, j
    raise ValueError(f"maze map has no {marker!r} cell")


def d4rl_cell_xy(maze_map: list[list[Any]], ij: tuple[int, int], scaling: float = SCALING) -> np.ndarray:
    """D4RL frame: centre of cell (i, j) = (s*j - tx, s*i - ty), the origin at the reset cell's centre."""
    ri, rj = _find_cell(maze_map, "r")
    return np.array([scaling * (ij[1] - rj), scaling * (ij[0] - ri)])


def d4rl_to_env_offset(maze_map: list[list[Any]], scaling: float = SCALING) -> np.ndarray:
    """env_xy - d4rl_xy when the env is built from `env_map_from_d4rl(maze_map)` (a pure translation)."""
    rows, cols = len(maze_map), len(maze_map[0])
    ri, rj = _find_cell(maze_map, "r")
    return np.array([scaling / 2 - cols * scaling / 2 + scaling * rj, scaling / 2 - rows * scaling / 2 + scaling * ri])


def d4rl_to_env_xy(xy: np.ndarray, maze_map: list[list[Any]], scaling: float = SCALING) -> np.ndarray:
    return np.asarray(xy, dtype=np.float64) + d4rl_to_env_offset(maze_map, scaling)


def env_to_d4rl_xy(xy: np.ndarray, maze_map: list[list[Any]], scaling: float = SCALING) -> np.ndarray:
    return np.asarray(xy, dtype=np.float64) - d4rl_to_env_offset(maze_map, scaling)


def env_map_from_d4rl(maze_map: list[list[Any]]) -> list[list[Any]]:
    """The gymnasium-robotics map of a D4RL map: rows reversed (so no mirror image), 'R'/'G' -> 'r'/'g'."""

    def cell(c: Any) -> Any:
        return c.lower() if isinstance(c, str) else int(c)

    return [[cell(c) for c in row] for row in reversed(maze_map)]


def eval_env_map(maze: str) -> list[list[Any]]:
    """The map the evaluation env is built from (gymnasium-robotics orientation)."""
    if maze == "ultra":
        return env_map_from_d4rl(ultra_d4rl_map())
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium_robotics' import-time notices (Adroit reward versions)
        from gymnasium_robotics.envs.maze import maps

    base = {"medium": maps.MEDIUM_MAZE, "large": maps.LARGE_MAZE}[maze]
    out = [[1 if c == 1 else 0 for c in row] for row in base]
    (ri, rj), (gi, gj) = D4RL_EVAL_CELLS[maze]
    out[ri][rj], out[gi][gj] = "r", "g"
    return out


def env_maze_meta(maze: str) -> dict[str, Any]:
    """The views' maze keys (harness.data.maze) in the evaluation env's gymnasium-robotics frame, where
    cell (i, j) of an L x W map is centred at ((j + 1/2) s - W s / 2, L s / 2 - (i + 1/2) s): with the
    rows reversed, (j s - ox, i s - oy) for (ox, oy) = ((W - 1) s / 2, (L - 1) s / 2)."""
    rows = [[1 if c == 1 else 0 for c in row] for row in reversed(eval_env_map(maze))]
    length, width = len(rows), len(rows[0])
    offset = [(width - 1) * SCALING / 2, (length - 1) * SCALING / 2]
    return Maze(np.array(rows), SCALING, offset).as_meta()


# ---------------------------------------------------------------- evaluation env


def _register_gymnasium_robotics() -> None:
    import warnings

    import gymnasium as gym

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import gymnasium_robotics

    gym.register_envs(gymnasium_robotics)


def apply_d4rl_ant_dynamics(model: Any) -> None:
    """Make gymnasium's ant behave like D4RL's: 0.02 s timestep, torque 30*a, D4RL's contact solimp."""
    model.opt.timestep = D4RL_TIMESTEP
    model.actuator_gear[:, 0] = D4RL_GEAR
    model.geom_solimp[:, :3] = D4RL_SOLIMP


def make_gym_env(task: str) -> Any:
    """The gymnasium-robotics AntMaze evaluation env of `task` (with its TimeLimit)."""
    import warnings

    import gymnasium as gym

    maze, _ = parse_task(task)
    _register_gymnasium_robotics()
    steps = int(ultra_layout()["max_episode_steps"]) if maze == "ultra" else D4RL_EPISODE_STEPS[maze]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "AntMaze_*-v4 is out of date": v4 is what Minari's data used
        env = gym.make(
            ENV_IDS[task],
            maze_map=eval_env_map(maze),
            continuing_task=True,
            reset_target=False,
            max_episode_steps=steps,
        )
    if maze == "ultra":
        apply_d4rl_ant_dynamics(env.unwrapped.ant_env.model)
        env.unwrapped.position_noise_range = 0.0  # D4RL's own reset noise is applied by the eval env
    return env


def flat_observation(ob: dict[str, np.ndarray]) -> np.ndarray:
    """xy (achieved_goal) followed by the 27 proprioceptive dims: D4RL's 29-dim observation."""
    return np.concatenate([ob["achieved_goal"], ob["observation"]]).astype(np.float32)


class AntMazeEvalEnv:
    """EvalEnv over a gymnasium-robotics AntMaze with D4RL's fixed goal and 0.5 success radius."""

    def __init__(self, task: str) -> None:
        self.task = task
        self.maze, _ = parse_task(task)
        self.env = make_gym_env(task)
        self.max_episode_steps = int(self.env.spec.max_episode_steps)
        self.goal_xy = np.zeros(2)

    @property
    def unwrapped(self) -> Any:
        return self.env.unwrapped

    def is_success(self, xy: np.ndarray) -> bool:
        return bool(np.linalg.norm(np.asarray(xy)[:2] - self.goal_xy) <= SUCCESS_RADIUS)

    def _d4rl_reset(self, seed: int) -> np.ndarray:
        """D4RL's start noise on the ant and D4RL's goal sampling (ultra); returns the new observation."""
        rng = np.random.default_rng(seed)
        ant = self.unwrapped.ant_env
        qpos = ant.data.qpos.copy() + rng.uniform(-D4RL_QPOS_NOISE, D4RL_QPOS_NOISE, ant.model.nq)
        qvel = ant.data.qvel.copy() + D4RL_QVEL_NOISE * rng.standard_normal(ant.model.nv)
        ant.set_state(qpos, qvel)
        d4rl_map = ultra_d4rl_map()
        # HIQL's d4rl_ext goal_sampler with TAP's shifted `_rowcol_to_xy` (suites/d4rl_protocol.py): x in [51, 52.5],
        # y in [35, 36.5] in the D4RL frame, as the paper's baselines were evaluated
        goal = goal_xy(d4rl_cell_xy(d4rl_map, _find_cell(d4rl_map, "g")), CELL_SHIFT["ultra"], rng)
        self.unwrapped.goal = d4rl_to_env_xy(goal, d4rl_map)
        self.unwrapped.update_target_site_pos()
        return self.unwrapped._get_obs(ant._get_obs())

    def reset(self, task: EvalTask, seed: int) -> tuple[np.ndarray, np.ndarray]:
        ob, _ = self.env.reset(seed=seed, options=task.options or None)
        if self.maze == "ultra":
            ob = self._d4rl_reset(seed)
        self.goal_xy = np.array(self.unwrapped.goal, dtype=np.float64)
        obs = flat_observation(ob)
        goal = obs.copy()
        goal[:2] = self.goal_xy
        return obs, goal

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        ob, _, terminated, truncated, _ = self.env.step(np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0))
        obs = flat_observation(ob)
        success = self.is_success(obs[:2])
        return obs, float(success), bool(success or terminated or truncated)


# ---------------------------------------------------------------- the suite


def d4rl_present(task: str) -> bool:
    """Whether the D4RL data of `task` are in place (Minari's folder, or the ultra HDF5 file)."""
    maze, kind = parse_task(task)
    if maze == "ultra":
        return ultra_path(kind).is_file()
    return (minari_location() / MINARI_IDS[task] / "data" / "metadata.json").is_file()


def ultra_path(kind: str) -> Path:
    name = ultra_layout()["datasets"][ULTRA_KIND_TO_DATASET[kind]].split()[0]
    return data_dir() / "antmaze-ultra" / name


def _convert_xy(array: np.ndarray, offset: np.ndarray) -> np.ndarray:
    out = np.array(array, dtype=np.float32, copy=True)
    out[:, :2] += offset.astype(np.float32)
    return out


def with_expert_digest(data: GoalDataset, expert: Path) -> GoalDataset:
    """The generated data with the digest of the ant expert file in their meta (`inputs`, which the engine
    records per cell in the run's manifest): the file generation uses now. A dataset cached before the
    expert changed keeps its arrays, whose own hash (`harness.data.dataset.fingerprint`) tells them apart."""
    digest = file_digest(expert) if expert.is_file() else "missing"
    inputs = {**data.meta.get("inputs", {}), expert.name: digest}
    return dataclasses.replace(data, meta={**data.meta, "inputs": inputs})


@dataclass(frozen=True)
class AntMazeSuite:
    name: str = "antmaze"
    description: str = (
        "ant in mazes: OGBench-protocol navigate/stitch data generated here (medium/large/giant/"
        "ultra), the paper's D4RL files (Minari medium/large, ultra HDF5) where placed, and *-gen: "
        "D4RL-protocol diverse/play data generated here (not D4RL's files)"
    )
    experts: tuple[str, ...] = ("ant",)

    @property
    def tasks(self) -> tuple[str, ...]:
        return all_tasks()

    def data_source(self, task: str) -> str:
        if D4RL_GEN.owns(task):
            return "generated here by D4RL's protocol (not D4RL's file)"
        if GENERATED.owns(task):
            return "generated here by OGBench's protocol"
        return "D4RL's file, placed by the user"

    def published_task(self, task: str) -> str | None:
        return D4RL_GEN.d4rl_task(task) if D4RL_GEN.owns(task) else None

    @property
    def profiles(self) -> dict[str, Profile]:
        # cpu: 50k updates, evaluated every 10k on 5 tasks x 10 episodes: a HIQL cell of about 11
        # minutes alone on this project's 2-core reference machine. The larger mazes get 200k (every 25k):
        # HIQL stays at 0-8 % on antmaze-large up to 125k updates and leaves the floor only after
        # (measured, with the learning curves against OGBench's 1M-update numbers, in
        # reports/antmaze-cpu-calibration.md); giant and ultra are not calibrated and get large's. The *-gen
        # tasks of the large and ultra mazes (D4RL's protocol) get large's too: the maze is the same, the data
        # are not (reports/antmaze-d4rl-protocol.md says what is calibrated on them).
        larger = {**GENERATED.beyond_medium(200_000, 25_000), **D4RL_GEN.beyond_medium(200_000, 25_000)}
        cpu = Profile("cpu", train_steps=50_000, eval_every=10_000, eval_episodes=10, task_budgets=larger)
        return {**paper_scale_profiles(), "cpu": cpu}

    def train_expert(self, name: str, out: Path | None, seed: int, train_steps: int | None) -> str:
        """`harness data expert ant`: retrain the data-collection ant (datagen/ant_expert_sac.py), gate it, ship it."""
        from datagen import ant_expert_sac
        from suites.ant_expert import ant_expert_path

        cfg = ant_expert_sac.SACConfig() if train_steps is None else ant_expert_sac.SACConfig(train_steps=train_steps)
        card = ant_expert_sac.retrain(out, seed=seed, cfg=cfg)
        final = card["training"]["shipped_directional"]
        return (
            f"ant expert (snapshot at {final['env_steps']} env steps): directional return "
            f"{final['return_mean']:.1f} +- {final['return_std']:.1f} over {final['episodes']} episodes; "
            f"oracle-driven success {card['quality_gate']['oracle_success']}; "
            f"wrote {out or ant_expert_path()}"
        )

    def default_tasks(self) -> tuple[tuple[str, ...], str]:
        """The D4RL tasks whose files are here, else the generated tasks; and a line saying which."""
        present = tuple(t for t in D4RL_TASKS if d4rl_present(t))
        if present:
            return present, f"antmaze: D4RL files found for {', '.join(present)}; running those (the paper's data)"

        from suites.ant_expert import ant_expert_path  # here, not at the top: it imports jax

        expert = ant_expert_path()
        walker = f"the ant expert {expert}" if expert.is_file() else "an ant expert (none yet)"
        return GENERATED.tasks, (
            "antmaze: no D4RL files here; running the OGBench-protocol tasks generated offline with "
            f"{walker} (--tasks picks others)"
        )

    def _hint(self, task: str) -> str:
        return f"run `harness data fetch {task}` where there is network"

    def dataset(self, task: str, profile: str) -> GoalDataset:
        if GENERATED.owns(task) or D4RL_GEN.owns(task):
            from suites.ant_expert import ant_expert_path

            family = GENERATED if GENERATED.owns(task) else D4RL_GEN
            return with_expert_digest(family.generate(task, profile), ant_expert_path())
        maze, kind = parse_task(task)
        meta = {
            "suite": self.name,
            "task": task,
            "profile": profile,
            "xy_frame": "gymnasium-robotics",
            "env_id": ENV_IDS[task],
        }
        if maze != "ultra":
            from harness.data.loaders import load_minari

            data = load_minari(MINARI_IDS[task], observation_keys=MINARI_OBSERVATION_KEYS, hint=self._hint(task))
            meta = {**data.meta, **meta, **env_maze_meta(maze), "minari_id": MINARI_IDS[task]}
            return dataclasses.replace(data, meta=meta)
        from harness.data.loaders import load_d4rl_hdf5

        path = ultra_path(kind)
        url = ULTRA_URL.format(name=path.name)
        data = load_d4rl_hdf5(
            path,
            recompute_ends_from_xy=ULTRA_XY_JUMP,
            hint=f"{self._hint(task)}, or download {url} to that path by hand",
        )
        d4rl_map = ultra_d4rl_map()
        offset = d4rl_to_env_offset(d4rl_map)
        extras = dict(data.extras)
        for key in ("infos/qpos", "infos/goal"):
            if key in extras and extras[key].ndim == 2 and extras[key].shape[1] >= 2:
                extras[key] = _convert_xy(extras[key], offset)
        meta.update(env_maze_map=env_map_from_d4rl(d4rl_map), d4rl_to_env_offset=offset.tolist(), **env_maze_meta(maze))
        return dataclasses.replace(
            data,
            observations=_convert_xy(data.observations, offset),
            next_observations=_convert_xy(data.next_observations, offset),
            extras=extras,
            meta={**data.meta, **meta},
        )

    def fetch(self, task: str) -> Path:
        if GENERATED.owns(task) or D4RL_GEN.owns(task):
            raise HarnessError(f"{task} is generated here, not downloaded; run `harness data generate {task}`")
        maze, kind = parse_task(task)
        if maze != "ultra":
            return fetch_minari(MINARI_IDS[task])
        dest = ultra_path(kind)
        return dest if dest.is_file() else fetch_url(ULTRA_URL.format(name=dest.name), dest)

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        if GENERATED.owns(task):
            return GENERATED.eval_tasks(task)
        if D4RL_GEN.owns(task):
            return D4RL_GEN.eval_tasks(task)
        parse_task(task)
        return (EvalTask("d4rl-goal"),)

    def make_env(self, task: str) -> AntMazeEvalEnv | locomaze.LocoMazeEvalEnv | D4RLProtocolEvalEnv:
        if GENERATED.owns(task):
            return GENERATED.make_env(task)
        return D4RL_GEN.make_env(task) if D4RL_GEN.owns(task) else AntMazeEvalEnv(task)

    def score(self, progress: np.ndarray) -> float:
        return default_score(progress)

    def algo_overrides(self, task: str, algo: str) -> dict[str, Any]:
        """The rows of ALGO_SETTINGS, then of a generated task's maze, that match `task` and `algo`'s family; a
        D4RL-protocol task (`-gen`) takes the rows of the D4RL task it stands for."""
        if D4RL_GEN.owns(task):
            return resolve_settings(ALGO_SETTINGS, D4RL_GEN.d4rl_task(task), algo)
        if not GENERATED.owns(task):
            parse_task(task)
        return resolve_settings((*ALGO_SETTINGS, *GENERATED.settings()), task, algo)


SUITE = AntMazeSuite()
