"""CALVIN suite: HIQL's state-based CALVIN data (task `calvin`).

Data. HIQL trains on `calvin.gz` (from the SkiMo release, github.com/clvrai/skimo), a gzip-compressed
pickle. Its layout, as HIQL's main.py reads it: a sequence of episodes, each a dict with
  'obs'     float array (T, D), D >= 21 (robot_obs 15 + scene_obs 24 in CALVIN)
  'actions' float array (T, 7)  (action t is taken in state t; HIQL uses actions[:-1])
  'dones'   array (T,)          (an episode with len(obs) < len(dones) is incomplete and skipped)
HIQL keeps the first 21 observation dims (the robot and the non-floating objects: sliding door,
drawer, button, switch, lightbulb, green light) and builds the transitions (obs[t], actions[t],
obs[t+1]) of each episode. A pickle can run arbitrary code when loaded, so the suite never unpickles
on its own: `convert_calvin_pickle(src, dst, allow_pickle=True)` (or
`python -m suites.calvin convert calvin.gz --allow-pickle`) converts it once, with an unpickler that
only admits numpy arrays and plain containers, into an OGBench-format .npz (written atomically)
at $HARNESS_HOME/data/calvin/calvin.npz, which the suite loads from then on.

Evaluation (HIQL): 360-step episodes; the goal is an observation (the dataset's first, or the reset
observation when no dataset is present) whose scene dims 15:21 are set to
(0.25, 0.15, 0, 0.088, 1, 1): slider left, drawer open, button, switch on, lightbulb on, LED on, i.e.
the 4 subtasks open_drawer, turn_on_lightbulb, move_slider_left, turn_on_led; the episode ends when all
4 are done; score = completed subtasks x 25. The simulator, `calvin_env`, is not on PyPI: without it
`make_env` raises one HarnessError line saying how to install it; the dataset tools work without it.
"""

from __future__ import annotations

import argparse
import gzip
import importlib.util
import os
import pickle
import sys
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from harness.data.dataset import GoalDataset
from harness.errors import DatasetError, HarnessError
from harness.paths import data_dir
from harness.suite import EvalTask, Profile, default_score, paper_scale_profiles
from suites.settings import SettingsTable, resolve_settings

TASKS = ("calvin",)
OBS_DIM = 21
ACTION_DIM = 7
EPISODE_STEPS = 360
GOAL_SLICE = slice(15, 21)
GOAL_VALUES = np.array([0.25, 0.15, 0.0, 0.088, 1.0, 1.0], dtype=np.float32)
SUBTASKS = ("open_drawer", "turn_on_lightbulb", "move_slider_left", "turn_on_led")
INSTALL_HINT = (
    "CALVIN evaluation needs the `calvin_env` simulator, which is not on PyPI: install HIQL's copy "
    "(git clone https://github.com/seohongpark/HIQL && cd HIQL/calvin && ./install.sh) and set "
    "CALVIN_CONF_DIR to HIQL/src/envs/conf; the CALVIN dataset tools work without it"
)


def calvin_dir() -> Path:
    return data_dir() / "calvin"


def pickle_path() -> Path:
    return calvin_dir() / "calvin.gz"


def npz_path() -> Path:
    return calvin_dir() / "calvin.npz"


def _check_task(task: str) -> None:
    if task not in TASKS:
        raise HarnessError(f"unknown task {task!r}; valid choices: {', '.join(TASKS)}")


# ---------------------------------------------------------------- pickle -> npz


class _ArraysOnlyUnpickler(pickle.Unpickler):
    """Resolves only the globals numpy arrays and plain containers need; anything else is refused."""

    ALLOWED = frozenset(
        {
            ("numpy", "ndarray"),
            ("numpy", "dtype"),
            ("numpy.core.multiarray", "_reconstruct"),
            ("numpy._core.multiarray", "_reconstruct"),
            ("numpy.core.multiarray", "scalar"),
            ("numpy._core.multiarray", "scalar"),
            ("numpy.core.numeric", "_frombuffer"),
            ("numpy._core.numeric", "_frombuffer"),
            ("_codecs", "encode"),
            ("collections", "OrderedDict"),
        }
    )

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) not in self.ALLOWED:
            raise pickle.UnpicklingError(f"it references {module}.{name}, which a data file has no need of")
        return super().find_class(module, name)


def _episodes_to_arrays(data: Any, src: Path) -> dict[str, np.ndarray]:
    """HIQL's processing of calvin.gz, as OGBench-format visited states (one terminal per episode)."""
    if not isinstance(data, Sequence) or isinstance(data, (str, bytes)):
        raise DatasetError(f"{src} holds a {type(data).__name__}, not a list of episodes; fetch calvin.gz again")
    observations, actions, terminals = [], [], []
    for k, episode in enumerate(data):
        if not isinstance(episode, Mapping) or not {"obs", "actions", "dones"} <= set(episode):
            found = sorted(episode) if isinstance(episode, Mapping) else type(episode).__name__
            raise DatasetError(f"{src}: episode {k} lacks the keys 'obs', 'actions', 'dones' (has {found})")
        obs, acts = np.asarray(episode["obs"]), np.asarray(episode["actions"])
        if len(obs) < len(episode["dones"]) or len(obs) < 2:
            continue  # HIQL: skip incomplete trajectories
        if obs.ndim != 2 or obs.shape[1] < OBS_DIM or acts.ndim != 2 or acts.shape[1] != ACTION_DIM:
            raise DatasetError(
                f"{src}: episode {k} has obs {obs.shape} and actions {acts.shape}; expected "
                f"(T, >={OBS_DIM}) and (T, {ACTION_DIM})"
            )
        if len(acts) < len(obs) - 1:
            raise DatasetError(f"{src}: episode {k} has {len(acts)} actions for {len(obs)} states")
        rows = np.zeros((len(obs), ACTION_DIM), dtype=np.float32)
        rows[: len(obs) - 1] = acts[: len(obs) - 1]  # the last state's action is never used
        if len(acts) >= len(obs):
            rows[-1] = acts[len(obs) - 1]
        observations.append(obs[:, :OBS_DIM].astype(np.float32))
        actions.append(rows)
        terminals.append(np.arange(len(obs)) == len(obs) - 1)
    if not observations:
        raise DatasetError(f"{src} has no complete episodes")
    return {
        "observations": np.concatenate(observations),
        "actions": np.concatenate(actions),
        "terminals": np.concatenate(terminals),
    }


def convert_calvin_pickle(
    src: str | os.PathLike[str], dst: str | os.PathLike[str] | None = None, allow_pickle: bool = False
) -> Path:
    """Convert HIQL's `calvin.gz` (gzip-compressed pickle) once into an OGBench-format .npz (atomic write).

    Refuses unless `allow_pickle` is True: only convert files whose origin you trust. Even then the
    unpickler admits nothing but numpy arrays and plain containers.
    """
    from harness.data.loaders import write_ogbench_npz

    src = Path(src)
    dst = Path(dst) if dst is not None else npz_path()
    if not allow_pickle:
        raise DatasetError(
            f"{src} is a pickle, and loading a pickle can run arbitrary code; refusing to unpickle it without "
            f"explicit opt-in: if you trust where it came from, run `python -m suites.calvin convert {src} "
            "--allow-pickle` (or convert_calvin_pickle(..., allow_pickle=True))"
        )
    if not src.is_file():
        raise DatasetError(f"CALVIN pickle {src} not found; place HIQL's calvin.gz there")
    try:
        with gzip.open(src, "rb") as f:
            data = _ArraysOnlyUnpickler(f).load()
    except pickle.UnpicklingError as exc:
        raise DatasetError(f"refusing to load {src}: {exc}") from exc
    except (OSError, EOFError, ValueError, TypeError, zlib.error, AttributeError, IndexError) as exc:
        raise DatasetError(
            f"{src} is truncated, corrupt or not a gzip-compressed pickle "
            f"({type(exc).__name__}: {exc}); fetch calvin.gz again"
        ) from exc
    return write_ogbench_npz(dst, **_episodes_to_arrays(data, src))


# ---------------------------------------------------------------- evaluation


class CalvinBackend(Protocol):
    """The simulator behind CalvinEvalEnv: 21-dim observations and the set of subtasks done so far."""

    def reset(self, seed: int) -> np.ndarray: ...

    def step(self, action: np.ndarray) -> tuple[np.ndarray, set[str]]: ...


class HiqlCalvinBackend:
    """HIQL's CalvinEnv (src/envs/calvin.py) on calvin_env's PlayTableSimEnv, configured by HIQL's
    hydra config `calvin.yaml` (scene D, static camera only, the 4 customized tasks) in CALVIN_CONF_DIR.
    Not exercised by the tests here (no calvin_env); it follows HIQL's code step for step."""

    HIQL_ONLY_KEYS = (
        "id",
        "screen_size",
        "action_repeat",
        "frame_stack",
        "absorbing_state",
        "pixel_ob",
        "state_ob",
        "num_sequences",
        "data_path",
        "save_dir",
        "record",
        "max_episode_steps",
        "reward_norm",
    )

    def __init__(self) -> None:
        conf_dir = os.environ.get("CALVIN_CONF_DIR")
        if not conf_dir or not (Path(conf_dir) / "calvin.yaml").is_file():
            raise HarnessError(f"CALVIN_CONF_DIR must name HIQL's src/envs/conf (with calvin.yaml); {INSTALL_HINT}")
        import hydra
        from calvin_env.envs.play_table_env import PlayTableSimEnv
        from hydra import compose, initialize_config_dir

        with initialize_config_dir(config_dir=str(Path(conf_dir).resolve()), version_base=None):
            cfg = compose(config_name="calvin")
        kwargs = {k: v for k, v in cfg.items() if k not in self.HIQL_ONLY_KEYS}
        tasks = kwargs.pop("tasks")
        self.env = PlayTableSimEnv(**kwargs)
        self.tasks = hydra.utils.instantiate(tasks)
        self.targets = list(self.tasks.tasks.keys())
        self.start_info: Any = None
        self.done: set[str] = set()

    def _obs(self) -> np.ndarray:
        state = self.env.get_state_obs()
        return np.concatenate([state["robot_obs"], state["scene_obs"]])[:OBS_DIM].astype(np.float32)

    def reset(self, seed: int) -> np.ndarray:
        np.random.seed(seed % (2**31))
        self.env.reset()
        self.start_info = self.env.get_info()
        self.done = set()
        return self._obs()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, set[str]]:
        env_action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0).copy()
        env_action[-1] = 1.0 if env_action[-1] >= 0 else -1.0  # HIQL: binary gripper
        self.env.robot.apply_action(env_action)
        for _ in range(self.env.action_repeat):
            self.env.p.stepSimulation(physicsClientId=self.env.cid)
        self.env.scene.step()
        completed = self.tasks.get_task_info_for_set(self.start_info, self.env.get_info(), self.targets)
        self.done |= set(completed) & set(self.targets)
        return self._obs(), set(self.done)


class CalvinEvalEnv:
    """EvalEnv: HIQL's fixed 4-subtask goal; progress = subtasks done / 4; 360 steps."""

    def __init__(self, backend: CalvinBackend, base_observation: np.ndarray | None = None) -> None:
        self.backend = backend
        self.base_observation = None if base_observation is None else np.asarray(base_observation, np.float32)
        self.max_episode_steps = EPISODE_STEPS
        self.t = 0

    def goal_for(self, observation: np.ndarray) -> np.ndarray:
        base = self.base_observation if self.base_observation is not None else observation
        goal = np.array(base, dtype=np.float32, copy=True)
        goal[GOAL_SLICE] = GOAL_VALUES
        return goal

    def reset(self, task: EvalTask, seed: int) -> tuple[np.ndarray, np.ndarray]:
        self.t = 0
        obs = np.asarray(self.backend.reset(seed), dtype=np.float32)
        return obs, self.goal_for(obs)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool]:
        obs, done_tasks = self.backend.step(np.asarray(action))
        self.t += 1
        count = len(set(done_tasks) & set(SUBTASKS))
        return (
            np.asarray(obs, dtype=np.float32),
            count / len(SUBTASKS),
            count == len(SUBTASKS) or self.t >= self.max_episode_steps,
        )


def calvin_env_available() -> bool:
    return importlib.util.find_spec("calvin_env") is not None


@lru_cache(maxsize=4)
def _first_observation(path: str, mtime: float) -> np.ndarray:
    with np.load(path) as z:
        return np.asarray(z["observations"][0], dtype=np.float32)


# ---------------------------------------------------------------- the suite


# Per-(task, family) settings (suites/settings.py): HIQL's README runs its IQL baseline on CALVIN
# with AWR temperature 1 and expectile 0.7.
ALGO_SETTINGS: SettingsTable = (("*", "gciql", {"alpha": 1.0, "expectile": 0.7}),)


@dataclass(frozen=True)
class CalvinSuite:
    name: str = "calvin"
    description: str = "CALVIN (HIQL's state-based data): 21-dim states, fixed 4-subtask goal, 360 steps"
    tasks: tuple[str, ...] = TASKS

    @property
    def profiles(self) -> dict[str, Profile]:
        return paper_scale_profiles()

    def _missing(self) -> DatasetError:
        gz, npz = pickle_path(), npz_path()
        if gz.is_file():
            return DatasetError(
                f"CALVIN data {npz} not found, but {gz} is there: convert it once with "
                f"`python -m suites.calvin convert {gz} --allow-pickle` (it is a pickle; only if "
                "you trust its origin)"
            )
        return DatasetError(
            f"CALVIN data {npz} not found; download HIQL's calvin.gz (instructions at "
            f"github.com/clvrai/skimo), place it at {gz} and run `python -m suites.calvin convert "
            f"{gz} --allow-pickle`"
        )

    def dataset(self, task: str, profile: str) -> GoalDataset:
        from harness.data.loaders import load_ogbench_npz

        _check_task(task)
        path = npz_path()
        if not path.is_file():
            raise self._missing()
        data = load_ogbench_npz(path, hint=f"delete it and convert {pickle_path()} again")
        data.meta.update(suite=self.name, task=task, profile=profile)
        return data

    def fetch(self, task: str) -> Path:
        _check_task(task)
        if npz_path().is_file():
            return npz_path()
        raise self._missing()

    def eval_tasks(self, task: str) -> tuple[EvalTask, ...]:
        _check_task(task)
        return (EvalTask("4-subtasks"),)

    def make_env(self, task: str) -> CalvinEvalEnv:
        _check_task(task)
        if not calvin_env_available():
            raise HarnessError(INSTALL_HINT)
        path = npz_path()
        base = _first_observation(str(path), path.stat().st_mtime) if path.is_file() else None
        return CalvinEvalEnv(HiqlCalvinBackend(), base_observation=base)

    def score(self, progress: np.ndarray) -> float:
        return default_score(progress)  # completed subtasks / 4 x 100 = subtasks x 25

    def algo_overrides(self, task: str, algo: str) -> dict[str, Any]:
        """The rows of ALGO_SETTINGS that match `task` and `algo`'s family."""
        _check_task(task)
        return resolve_settings(ALGO_SETTINGS, task, algo)


SUITE = CalvinSuite()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m suites.calvin", description="CALVIN dataset tools")
    sub = parser.add_subparsers(dest="command", required=True)
    conv = sub.add_parser("convert", help="convert HIQL's calvin.gz (a pickle) once into the suite's .npz")
    conv.add_argument("src", nargs="?", default=None, help=f"the pickle (default {pickle_path()})")
    conv.add_argument("--out", default=None, help=f"output .npz (default {npz_path()})")
    conv.add_argument("--allow-pickle", action="store_true", help="I trust this file: unpickle it")
    args = parser.parse_args(argv)
    try:
        out = convert_calvin_pickle(args.src or pickle_path(), args.out, allow_pickle=args.allow_pickle)
    except HarnessError as exc:
        print(f"calvin: error: {exc}", file=sys.stderr)
        return 2
    with np.load(out) as z:
        print(f"wrote {out}: {len(z['observations'])} states, {int(z['terminals'].sum())} episodes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
