"""Read published offline datasets (OGBench npz, Minari, D4RL HDF5) into a `GoalDataset`.

Every failure a user can cause (missing file, truncated or corrupt file, missing keys, unknown Minari
id) ends in a `DatasetError` whose one-line message names the file or dataset and says what to do; the
optional `hint` of each loader is appended so a suite can name the exact command that fetches the data.
"""

from __future__ import annotations

import os
import zipfile
import zlib
from collections import defaultdict
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import h5py
import minari
import numpy as np

from harness.data.dataset import GoalDataset, episode_ends_from_jumps, from_trajectory_arrays
from harness.data.maze import POSITION_DIMS
from harness.errors import DatasetError
from harness.paths import atomic_path

PathLike = str | os.PathLike[str]

# Failures of numpy/h5py/minari when a file is truncated, corrupt or not in the expected format.
_READ_ERRORS = (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile, zlib.error)

# Per-state arrays OGBench stores next to the observations (`add_info=True` in ogbench.utils).
_OGBENCH_INFO_KEYS = ("qpos", "qvel", "button_states")
_OGBENCH_ROW_KEYS = (
    "observations",
    "actions",
    "terminals",
    "next_observations",
    "valids",
    *_OGBENCH_INFO_KEYS,
)


def _one_line(text: str) -> str:
    return " ".join(text.split())


@contextmanager
def _about(what: str, hint: str) -> Iterator[None]:
    """Turn every read or consistency failure inside the block into one DatasetError naming `what`."""
    suffix = f"; {hint}" if hint else ""
    try:
        yield
    except DatasetError as exc:
        raise DatasetError(_one_line(f"{what}: {exc}{suffix}")) from exc
    except _READ_ERRORS as exc:
        problem = f"is truncated, corrupt or in the wrong format ({type(exc).__name__}: {exc})"
        raise DatasetError(_one_line(f"{what} {problem}; delete it and fetch it again{suffix}")) from exc


def _require_file(path: Path) -> None:
    if not path.is_file():
        raise DatasetError("not found; place the file there")


def _require_keys(found: Iterable[str], required: Iterable[str]) -> None:
    found = set(found)
    missing = [k for k in required if k not in found]
    if missing:
        raise DatasetError(
            f"lacks required keys {missing} (has {sorted(found)}); "
            "point the loader at a file in this format or fetch it again"
        )


def _check_rows(arrays: Mapping[str, np.ndarray]) -> None:
    """All arrays must have one row per row of `observations`."""
    n = len(arrays["observations"])
    wrong = {k: np.shape(v)[:1] for k, v in arrays.items() if np.ndim(v) == 0 or len(v) != n}
    if wrong:
        raise DatasetError(f"arrays {wrong} do not have {n} rows like 'observations'; fetch the file again")


def _as_goal_dims(goal_dims: Sequence[int] | None) -> tuple[int, ...] | None:
    return None if goal_dims is None else tuple(int(d) for d in goal_dims)


def _from_transitions(
    observations: np.ndarray,
    actions: np.ndarray,
    next_observations: np.ndarray,
    ends: np.ndarray,
    goal_dims: Sequence[int] | None,
    extras: dict[str, np.ndarray],
    meta: dict[str, Any],
) -> GoalDataset:
    """Build a dataset whose rows already are transitions; the last row is forced to be an end."""
    ends = np.asarray(ends, dtype=bool).copy()
    if len(ends):
        ends[-1] = True
    return GoalDataset(
        observations=np.asarray(observations, dtype=np.float32),
        actions=np.asarray(actions, dtype=np.float32),
        next_observations=np.asarray(next_observations, dtype=np.float32),
        episode_ends=ends,
        goal_dims=_as_goal_dims(goal_dims),
        extras=extras,
        meta=meta,
    )


# ---------------------------------------------------------------- OGBench npz


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    archive = np.load(path, allow_pickle=False)
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise DatasetError("holds a single .npy array, not an npz archive; point the loader at the npz file")
    with archive:
        return {k: archive[k] for k in archive.files}


def load_ogbench_npz(path: PathLike, goal_dims: Sequence[int] | None = None, hint: str = "") -> GoalDataset:
    """Load a dataset file in the format OGBench publishes (as `ogbench.utils.load_dataset` reads it).

    The file stores visited states: `observations`, `actions` and `terminals` (True on the last stored
    state of each episode), optionally `qpos`/`qvel`/`button_states` (kept as extras). Two processed
    variants are understood too: a file with `valids` (OGBench's compact form, where valids == 0 marks
    the state closing each episode, which only serves as a next observation) and a file with
    `next_observations` (rows already are transitions; `terminals` marks the last one of each episode,
    and rows with valids == 0, if `valids` is present, are dropped).
    """
    path = Path(path)
    with _about(f"OGBench dataset file {path}", hint):
        _require_file(path)
        arrays = _read_npz(path)
        _require_keys(arrays, ("observations", "actions", "terminals"))
        _check_rows({k: arrays[k] for k in _OGBENCH_ROW_KEYS if k in arrays})
        extras = {k: arrays[k] for k in _OGBENCH_INFO_KEYS if k in arrays}
        meta = {"source": str(path)}
        if "next_observations" in arrays:
            keep = arrays["valids"].astype(bool) if "valids" in arrays else slice(None)
            return _from_transitions(
                arrays["observations"][keep],
                arrays["actions"][keep],
                arrays["next_observations"][keep],
                arrays["terminals"][keep],
                goal_dims,
                {k: v[keep] for k, v in extras.items()},
                meta,
            )
        ends = ~arrays["valids"].astype(bool) if "valids" in arrays else arrays["terminals"].astype(bool)
        return from_trajectory_arrays(
            arrays["observations"], arrays["actions"], ends, _as_goal_dims(goal_dims), extras, meta
        )


def write_ogbench_npz(
    path: PathLike, observations: np.ndarray, actions: np.ndarray, terminals: np.ndarray, **extra: np.ndarray
) -> Path:
    """Write visited states in OGBench's published format, atomically (no partial file on a crash).

    `terminals` is True on the last state of each episode; `extra` arrays (e.g. qpos, qvel) need one row
    per state. The file is readable by `ogbench.utils.load_dataset` and by `load_ogbench_npz`.
    """
    arrays = {
        "observations": np.asarray(observations),
        "actions": np.asarray(actions),
        "terminals": np.asarray(terminals, dtype=bool),
        **{k: np.asarray(v) for k, v in extra.items()},
    }
    lengths = {k: len(v) for k, v in arrays.items()}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"arrays for {path} must have one row per state, got lengths {lengths}")
    if not arrays["terminals"][-1]:
        raise ValueError(f"the last state written to {path} must be terminal")
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, **arrays)
    return path


# ---------------------------------------------------------------- Minari


def _minari_location() -> str:
    value = os.environ.get("MINARI_DATASETS_PATH")
    if value is None:
        return "MINARI_DATASETS_PATH (unset, so Minari looks in ~/.minari/datasets)"
    return f"MINARI_DATASETS_PATH={value}"


def _open_minari(dataset_id: str) -> minari.MinariDataset:
    try:
        return minari.load_dataset(dataset_id)
    except FileNotFoundError as exc:
        raise DatasetError(
            f"not found locally under {_minari_location()}; download it with `minari download {dataset_id}`"
            " or point MINARI_DATASETS_PATH at the folder that holds it"
        ) from exc


def _key_paths(tree: Mapping[str, Any], prefix: str = "") -> list[str]:
    """All leaf keys of a nested dict, nested ones written "a/b"."""
    paths = []
    for key, value in tree.items():
        name = f"{prefix}{key}"
        paths.extend(_key_paths(value, f"{name}/") if isinstance(value, Mapping) else [name])
    return paths


def _select(tree: Mapping[str, Any], key: str) -> np.ndarray:
    node: Any = tree
    for part in key.split("/"):
        if not isinstance(node, Mapping) or part not in node:
            raise DatasetError(f"has no observation key {key!r}; available: {_key_paths(tree)}")
        node = node[part]
    if isinstance(node, Mapping):
        raise DatasetError(f"observation key {key!r} is a dict; name its leaves: {_key_paths(node, key + '/')}")
    return np.asarray(node)


def flatten_observations(observations: Any, observation_keys: Sequence[str] | None) -> np.ndarray:
    """One episode's observations as one array: dict entries concatenated along the last axis, in order.

    `observation_keys` name the (possibly nested, "a/b") entries of dict observations; None means the
    observations are already an array.
    """
    if observation_keys is None:
        if isinstance(observations, Mapping):
            raise DatasetError(f"has dict observations; pass observation_keys from {_key_paths(observations)}")
        return np.asarray(observations)
    if not isinstance(observations, Mapping):
        raise DatasetError("has array observations, not dicts; pass observation_keys=None")
    parts = [_select(observations, key) for key in observation_keys]
    return np.concatenate([p if p.ndim > 1 else p[:, None] for p in parts], axis=-1)


def load_minari(
    dataset_id: str,
    observation_keys: Sequence[str] | None = None,
    goal_dims: Sequence[int] | None = None,
    hint: str = "",
) -> GoalDataset:
    """Load a local Minari dataset (found via MINARI_DATASETS_PATH) into transitions.

    An episode with L actions stores L + 1 observations; it yields the L transitions
    (o_t, a_t, o_{t+1}), the last of which is an episode end. Rewards, terminations and truncations
    become extras.
    """
    with _about(f"Minari dataset {dataset_id!r}", hint):
        dataset = _open_minari(dataset_id)
        columns: dict[str, list[np.ndarray]] = defaultdict(list)
        for episode in dataset.iterate_episodes():
            states = flatten_observations(episode.observations, observation_keys)
            steps = len(episode.actions)
            if len(states) != steps + 1:
                raise DatasetError(f"episode {episode.id} has {len(states)} observations for {steps} actions")
            columns["observations"].append(states[:-1])
            columns["next_observations"].append(states[1:])
            for key in ("actions", "rewards", "terminations", "truncations"):
                columns[key].append(np.asarray(getattr(episode, key)))
        if not columns["actions"]:
            raise DatasetError("has no episodes")
        ends = np.concatenate([np.arange(len(a)) == len(a) - 1 for a in columns["actions"]])
        merged = {k: np.concatenate(v) for k, v in columns.items()}
        extras = {k: merged[k] for k in ("rewards", "terminations", "truncations")}
        meta = {"source": f"minari:{dataset_id}"}
        return _from_transitions(
            merged["observations"],
            merged["actions"],
            merged["next_observations"],
            ends,
            goal_dims,
            extras,
            meta,
        )


# ---------------------------------------------------------------- D4RL HDF5


def _read_hdf5(path: Path) -> dict[str, np.ndarray]:
    """Top-level datasets plus every dataset under `infos/` (named "infos/..."); other groups are skipped."""
    arrays: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        for key, item in f.items():
            if isinstance(item, h5py.Dataset):
                arrays[key] = item[()]
        infos = f.get("infos")
        if isinstance(infos, h5py.Group):

            def read_info(name: str, item: h5py.Dataset | h5py.Group) -> None:
                if isinstance(item, h5py.Dataset):
                    arrays[f"infos/{name}"] = item[()]

            infos.visititems(read_info)
    return arrays


def d4rl_episode_ends(rows: Mapping[str, np.ndarray], terminals_end_episodes: bool = False) -> np.ndarray:
    """The episode-end flags of a D4RL file's rows (see `load_d4rl_hdf5`): `timeouts` where present, else
    `terminals`; with `terminals_end_episodes`, `timeouts | terminals`."""
    keys = ["timeouts"] if "timeouts" in rows else []
    if terminals_end_episodes or not keys:
        keys += [k for k in ("terminals",) if k in rows]
    return np.logical_or.reduce([np.asarray(rows[k]).astype(bool) for k in keys])


def load_d4rl_hdf5(
    path: PathLike,
    recompute_ends_from_xy: float | None = None,
    goal_dims: Sequence[int] | None = None,
    hint: str = "",
    terminals_end_episodes: bool = False,
) -> GoalDataset:
    """Load a D4RL-style HDF5 file (`observations`, `actions`, `terminals`/`timeouts`, `rewards`, `infos/*`).

    Rows are (s_t, a_t); the next state is the next row of the same episode, so the last row of each
    episode, which has no successor, is dropped, unless the file stores `next_observations`, in which
    case every row is kept. Extras: `rewards` and every `infos/...` dataset.

    Episode ends (`d4rl_episode_ends`): the `timeouts` flags where the file has them, else its `terminals`.
    D4RL's antmaze generator (scripts/generation/generate_ant_maze_datasets.py) resets only at the timeout,
    and relabel_antmaze_rewards.py rewrites `terminals` as "within 0.5 of the evaluation goal", so an
    antmaze terminal is not an episode end. `terminals_end_episodes=True` ends episodes at `terminals` too,
    for files whose terminals are real ends (D4RL's MuJoCo locomotion files: a fall). With
    `recompute_ends_from_xy` (a threshold), ends are wherever the xy position (observation dims 0-1) jumps
    by more than it between consecutive rows instead (as HIQL does for antmaze-ultra's files).
    """
    path = Path(path)
    with _about(f"D4RL dataset file {path}", hint):
        _require_file(path)
        arrays = _read_hdf5(path)
        _require_keys(arrays, ("observations", "actions"))
        end_keys = [k for k in ("terminals", "timeouts") if k in arrays]
        if recompute_ends_from_xy is None and not end_keys:
            raise DatasetError(
                "lacks both 'terminals' and 'timeouts', so its episode ends are unknown; "
                "pass recompute_ends_from_xy to find them from position jumps"
            )
        row_keys = ["observations", "actions", "next_observations", "rewards", *end_keys]
        row_keys += [k for k in arrays if k.startswith("infos/")]
        rows = {k: arrays[k] for k in row_keys if k in arrays}
        _check_rows(rows)
        observations = rows["observations"]
        if recompute_ends_from_xy is None:
            ends = d4rl_episode_ends(rows, terminals_end_episodes)
        else:
            ends = episode_ends_from_jumps(observations[:, list(POSITION_DIMS)], recompute_ends_from_xy)
        extras = {k: v for k, v in rows.items() if k == "rewards" or k.startswith("infos/")}
        meta = {"source": str(path)}
        if "next_observations" in rows:
            return _from_transitions(
                observations, rows["actions"], rows["next_observations"], ends, goal_dims, extras, meta
            )
        return from_trajectory_arrays(observations, rows["actions"], ends, _as_goal_dims(goal_dims), extras, meta)
