"""The scene's sub-task events and TRE's regions per feature set: `manipspace_regions.py`'s data part."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from algorithms.common.transition_regions import extract_skeletons
from algorithms.rdhrl import cluster_dims
from harness.data.dataset import GoalDataset
from harness.errors import HarnessError
from harness.registry import get_algorithm
from suites.manipspace import SUITE

TASK, PROFILE, ALGO = "scene-play", "cpu", "rdhrl"
CANDIDATES = ("suite:task", "suite:objects", "suite:arm", "full", "goal", "xy")
DEFAULT = "suite:task"  # the suite's setting (ALGO_SETTINGS)
WINDOWS = (5, 10)  # +-k steps
MOVE_M = 1e-3  # an object moves at step t when it is displaced more than this (m) from state t to t+1
GAP_STEPS = 3  # motion runs of one object separated by at most this many static steps are one run
MIN_RUN = 3  # motion runs shorter than this (after merging) are dropped
CONTROL_DRAWS = 20
SEED = 0
TOP_REGIONS = 12
TIMELINE_EPISODES = (0, 1)
TIMELINE_STEPS = 500
HIST_MAX = 30
MAJORITY = 0.9  # a region "is" a state (button unlocked, drawer open, ...) where this share of its steps are in it
SHOWN_FROM = 0.05  # what happens at a region's entries: listed from this share
ROOT = Path(__file__).resolve().parents[2]
REPORT = ROOT / "reports" / "manipspace-regions.md"
FIGURES = ROOT / "reports" / "manipspace-figures"
PACKAGES = ("numpy", "scikit-learn", "jax", "ogbench", "mujoco", "matplotlib")

# OGBench's scene_env.compute_observation: object xyz = (pos - center) * 10, drawer * 18, window * 15; a button's
# one-hot state, index 1 = state 1 = unlocked (white; state 0 locks the drawer for button 0, the window for button 1).
XYZ_CENTER = np.array([0.425, 0.0, 0.0])
XYZ_SCALE, DRAWER_SCALE, WINDOW_SCALE = 10.0, 18.0, 15.0
DRAWER_OPEN_BELOW, WINDOW_OPEN_ABOVE = -0.08, 0.1  # scene_env.set_new_target's open/closed tests (m)
CUBE_LIFTED_ABOVE = 0.03  # m; a cube at rest on the table has z = 0.02
TASK_NAMES = ("cube x", "cube y", "cube z", "b0 locked", "b0 unlocked", "b1 locked", "b1 unlocked", "drawer", "window")
MOVERS = ("cube", "drawer", "window")
OBJECTS = (*MOVERS, "button 0", "button 1")


@dataclass(frozen=True)
class Scene:
    """Scene-play's task state per episode: states 0..T of each (the T rows and the last next observation)."""

    cube: np.ndarray  # (E, T + 1, 3) m
    drawer: np.ndarray  # (E, T + 1) m
    window: np.ndarray  # (E, T + 1) m
    buttons: np.ndarray  # (E, T + 1, 2) int, 1 = unlocked

    @property
    def shape(self) -> tuple[int, int]:
        e, t1 = self.drawer.shape
        return e, t1 - 1


@dataclass(frozen=True)
class Events:
    """Sub-task events: (episode, step) of each, which object, and whether it ends a motion or toggles a button
    (end) or starts a motion (not end); plus the cleaned per-step motion mask of each moving object."""

    episode: np.ndarray
    step: np.ndarray
    obj: np.ndarray  # index into OBJECTS
    end: np.ndarray  # bool
    moving: np.ndarray  # (len(MOVERS), E, T) bool


@dataclass(frozen=True)
class Run:
    """TRE's output for one feature set and what is measured on it."""

    name: str
    dims: int
    seconds: float
    n_clusters: int
    n_regions: int
    labels: np.ndarray  # (n,)
    region_mask: np.ndarray  # (N,)
    entry_episode: np.ndarray
    entry_step: np.ndarray
    entry_region: np.ndarray
    has_next: float
    far_valid: float


def fixed_length(dataset: GoalDataset) -> tuple[int, int]:
    """(episodes, transitions per episode); the measures here assume equal lengths, as the suite makes them."""
    e = dataset.num_episodes
    t = dataset.size // e
    if e * t != dataset.size or not np.all(np.flatnonzero(dataset.episode_ends) == np.arange(1, e + 1) * t - 1):
        raise HarnessError(f"{TASK}: episodes are not all of one length")
    return e, t


def scene_state(dataset: GoalDataset) -> Scene:
    """The objects' state in metres and the buttons' lock states, read off the suite's `task` feature set
    (cube xyz, button 0 one-hot, button 1 one-hot, drawer, window)."""
    dims = dataset.meta["feature_sets"]["task"]
    if len(dims) != len(TASK_NAMES):
        raise HarnessError(f"{TASK}: expected {len(TASK_NAMES)} task dims, got {len(dims)}")
    e, t = fixed_length(dataset)
    rows = dataset.observations[:, dims].reshape(e, t, -1)
    last = dataset.next_observations[:, dims].reshape(e, t, -1)[:, -1:]
    x = np.concatenate([rows, last], axis=1).astype(np.float64)
    return Scene(
        cube=x[..., 0:3] / XYZ_SCALE + XYZ_CENTER,
        drawer=x[..., 7] / DRAWER_SCALE,
        window=x[..., 8] / WINDOW_SCALE,
        buttons=np.stack([x[..., 4] > 0.5, x[..., 6] > 0.5], axis=-1).astype(np.int64),
    )


def runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(row, first index, one past the last index) of every run of True in each row of a 2-D mask, row-major."""
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), np.int8)
    padded[:, 1:-1] = mask
    d = np.diff(padded, axis=1)
    row, start = np.nonzero(d == 1)
    _, stop = np.nonzero(d == -1)
    return row, start, stop


def clean_motion(moving: np.ndarray, gap: int, min_run: int) -> np.ndarray:
    """Merge runs of one row separated by at most `gap` False steps, then drop runs shorter than `min_run`."""
    row, start, stop = runs(moving)
    filled = moving.copy()
    bridge = (row[1:] == row[:-1]) & (start[1:] - stop[:-1] <= gap)
    for r, a, b in zip(row[1:][bridge], stop[:-1][bridge], start[1:][bridge]):
        filled[r, a:b] = True
    row, start, stop = runs(filled)
    kept = np.zeros_like(moving)
    for r, a, b in zip(row, start, stop):
        if b - a >= min_run:
            kept[r, a:b] = True
    return kept


def sub_task_events(scene: Scene) -> Events:
    """Starts and stops of each mover's cleaned motion runs, and button toggles. A start is the last state at rest
    before a run (step t of the first moving t -> t + 1), a stop the first state at rest after it; a toggle is the
    first state with the new lock state. Events at step 0 or T (the episode's bounds) are not counted."""
    e, t = scene.shape
    displacement = (
        np.linalg.norm(np.diff(scene.cube, axis=1), axis=-1),
        np.abs(np.diff(scene.drawer, axis=1)),
        np.abs(np.diff(scene.window, axis=1)),
    )
    moving = np.stack([clean_motion(d > MOVE_M, GAP_STEPS, MIN_RUN) for d in displacement])
    parts: list[tuple[np.ndarray, np.ndarray, int, bool]] = []
    for k in range(len(MOVERS)):
        row, start, stop = runs(moving[k])
        parts += [(row, start, k, False), (row, stop, k, True)]
    for b in range(scene.buttons.shape[-1]):
        row, step = np.nonzero(np.diff(scene.buttons[..., b], axis=1) != 0)
        parts.append((row, step + 1, len(MOVERS) + b, True))
    episode = np.concatenate([p[0] for p in parts])
    step = np.concatenate([p[1] for p in parts])
    obj = np.concatenate([np.full(len(p[0]), p[2]) for p in parts])
    end = np.concatenate([np.full(len(p[0]), p[3]) for p in parts])
    inside = (step > 0) & (step < t)
    order = np.lexsort((step[inside], episode[inside]))
    return Events(episode[inside][order], step[inside][order], obj[inside][order], end[inside][order], moving)


def nearest_distance(
    episode: np.ndarray, step: np.ndarray, ref_episode: np.ndarray, ref_step: np.ndarray, length: int
) -> np.ndarray:
    """Steps from each (episode, step) to the nearest reference step of its own episode (>= 2 * length: none)."""
    stride = 4 * length
    ref = np.sort(ref_episode.astype(np.int64) * stride + ref_step)
    if len(ref) == 0:
        return np.full(len(step), 2 * length)
    pos = episode.astype(np.int64) * stride + step
    i = np.searchsorted(ref, pos)
    after = np.abs(ref[np.minimum(i, len(ref) - 1)] - pos)
    before = np.abs(pos - ref[np.maximum(i - 1, 0)])
    return np.minimum(after, before)


def random_steps(counts: np.ndarray, length: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """counts[e] distinct uniformly random steps of each episode e: (episode, step)."""
    order = np.argsort(rng.random((len(counts), length)), axis=1)
    take = np.arange(length)[None, :] < counts[:, None]
    return np.repeat(np.arange(len(counts)), counts), order[take]


def run_tre(dataset: GoalDataset, name: str, episode_length: int) -> Run:
    """TRE through the registry's prepare, with the task's resolved cpu config and cluster_features=`name`."""
    algo = get_algorithm(ALGO)
    config = algo.config(PROFILE, {**SUITE.algo_overrides(TASK, ALGO), "cluster_features": name})
    started = time.perf_counter()
    prepared = algo.prepare(dataset, config)
    seconds = time.perf_counter() - started
    info, tables = prepared.info, prepared.tables
    labels = np.asarray(tables["labels"])
    mask = np.zeros(info["n_clusters"], bool)
    mask[info["regions"]] = True
    skeleton = extract_skeletons(labels, mask, dataset.episode_ends)
    return Run(
        name=name,
        dims=len(info["cluster_dims"]),
        seconds=seconds,
        n_clusters=int(info["n_clusters"]),
        n_regions=int(info["n_regions"]),
        labels=labels,
        region_mask=mask,
        entry_episode=skeleton.entry_index // episode_length,
        entry_step=skeleton.entry_index % episode_length,
        entry_region=skeleton.entry_region,
        has_next=float(np.mean(tables["has_next_entry"])),
        far_valid=float(np.mean(tables["far_entry_valid"])),
    )


def feature_sets(dataset: GoalDataset) -> tuple[list[str], list[str]]:
    """(the cluster_features values to run, a line per candidate left out and why)."""
    algo = get_algorithm(ALGO)
    chosen: dict[tuple[int, ...], str] = {}
    dropped = []
    for name in CANDIDATES:
        config = algo.config(PROFILE, {**SUITE.algo_overrides(TASK, ALGO), "cluster_features": name})
        try:
            dims = tuple(cluster_dims(dataset, config))
        except HarnessError as exc:
            dropped.append(f"`{name}`: refused by the config ({exc})")
            continue
        if dims in chosen:
            dropped.append(f"`{name}`: the same {len(dims)} dims as `{chosen[dims]}`, not run twice")
            continue
        chosen[dims] = name
    return list(chosen.values()), dropped
