"""Which features RD-HRL's TRE should cluster on in manipspace: transition regions of scene-play per feature set.

Usage: nice -n 10 .venv/bin/python reports/manipspace-regions.py
Writes reports/manipspace-regions.md and reports/manipspace-figures/manipspace-regions-{timeline,distances}.png.

For every `cluster_features` value that is valid on scene-play (the suite's feature sets `task`, `objects`, `arm`,
and `full`; `goal` is dropped where it names the same dims as another, `xy` where the config refuses it), TRE runs
through the registry's `rdhrl` `prepare` with the config the harness resolves for the task at the cpu profile (the
suite's settings, then `cluster_features` through the plugin's override function), so N, min_future_clusters,
tre_seed and H are the defaults of the day. It measures how many regions there are, their entries per episode, the
TE macro-step (steps between consecutive entries of an episode), and where entries fall relative to sub-task
events read off the data: a cube, the drawer or the window starts or stops moving (per-step displacement above a
threshold, short gaps merged and short runs dropped), or a button toggles its lock state. Each share of entries
near an event is set against the same share for uniformly random steps, as many per episode as there are entries.
"""

from __future__ import annotations

import importlib.metadata
import inspect
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from algorithms.common.transition_regions import MINIBATCH_SIZE, N_INIT, cluster_states, extract_skeletons
from algorithms.rdhrl import cluster_dims
from harness.data.dataset import GoalDataset
from harness.environment import lock_status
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
ROOT = Path(__file__).resolve().parent.parent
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


def macro_steps(run: Run) -> np.ndarray:
    """Steps between consecutive region entries of one episode (the TE backup's span d)."""
    same = run.entry_episode[1:] == run.entry_episode[:-1]
    return (run.entry_step[1:] - run.entry_step[:-1])[same]


def entry_counts(run: Run, episodes: int) -> np.ndarray:
    return np.bincount(run.entry_episode, minlength=episodes)


def near_shares(
    run: Run, events: Events, episodes: int, length: int, rng: np.random.Generator, select: np.ndarray | None = None
) -> dict[int, tuple[float, float, float]]:
    """For each k: (share of entries within +-k of a selected event, control mean, control sd over draws)."""
    sel = np.ones(len(events.step), bool) if select is None else select
    ref_e, ref_s = events.episode[sel], events.step[sel]
    dist = nearest_distance(run.entry_episode, run.entry_step, ref_e, ref_s, length)
    counts = entry_counts(run, episodes)
    control = [nearest_distance(*random_steps(counts, length, rng), ref_e, ref_s, length) for _ in range(CONTROL_DRAWS)]
    out = {}
    for k in WINDOWS:
        shares = np.array([np.mean(c <= k) for c in control])
        out[k] = (float(np.mean(dist <= k)), float(shares.mean()), float(shares.std()))
    return out


def event_kinds(events: Events) -> dict[str, np.ndarray]:
    """A mask over the events per kind: each mover's starts and stops, each button's toggles."""
    kinds = {}
    for i, name in enumerate(OBJECTS):
        of = events.obj == i
        if i < len(MOVERS):
            kinds[f"{name} start"], kinds[f"{name} stop"] = of & ~events.end, of & events.end
        else:
            kinds[f"{name} toggle"] = of
    return kinds


def recall_shares(
    run: Run, events: Events, episodes: int, length: int, rng: np.random.Generator
) -> dict[str, dict[int, tuple[float, float]]]:
    """Per kind of event ("all" and event_kinds) and k: (share of those events with an entry within +-k, the same
    for random steps, mean over draws)."""
    dist = nearest_distance(events.episode, events.step, run.entry_episode, run.entry_step, length)
    counts = entry_counts(run, episodes)
    control = [
        nearest_distance(events.episode, events.step, *random_steps(counts, length, rng), length)
        for _ in range(CONTROL_DRAWS)
    ]
    kinds = {"all": np.ones(len(dist), bool), **event_kinds(events)}
    return {
        kind: {
            k: (float(np.mean(dist[of] <= k)), float(np.mean([np.mean(c[of] <= k) for c in control]))) for k in WINDOWS
        }
        for kind, of in kinds.items()
    }


def discrete_state(scene: Scene) -> np.ndarray:
    """(E, T) code of the buttons' lock states and the drawer's and window's open/closed state (16 values)."""
    t = scene.shape[1]
    drawer_open = scene.drawer[:, :t] < DRAWER_OPEN_BELOW
    window_open = scene.window[:, :t] > WINDOW_OPEN_ABOVE
    return scene.buttons[:, :t, 0] + 2 * scene.buttons[:, :t, 1] + 4 * drawer_open + 8 * window_open


def purity(labels: np.ndarray, codes: np.ndarray, n_clusters: int) -> float:
    """Share of steps whose discrete state is their cluster's most common one."""
    joint = np.bincount(labels * 16 + codes.ravel(), minlength=16 * n_clusters).reshape(n_clusters, 16)
    return float(joint.max(axis=1).sum() / len(labels))


def motion_share(run: Run, events: Events, episodes: int, length: int, rng: np.random.Generator) -> tuple[float, float]:
    """(share of entries at a step where a cube, the drawer or the window moves, the same for the control)."""
    any_moving = events.moving.any(axis=0)
    counts = entry_counts(run, episodes)
    control = [any_moving[random_steps(counts, length, rng)].mean() for _ in range(CONTROL_DRAWS)]
    return float(any_moving[run.entry_episode, run.entry_step].mean()), float(np.mean(control))


def quartiles(x: np.ndarray) -> str:
    q1, q2, q3 = np.percentile(x, [25, 50, 75])
    return f"{q2:g} ({q1:g}-{q3:g})"


def pct(x: float) -> str:
    return f"{100 * x:.1f} %"


@dataclass(frozen=True)
class Measures:
    """What is measured on one Run."""

    macro: np.ndarray  # steps between consecutive entries of an episode
    per_episode: np.ndarray  # entries per episode
    near: dict[int, tuple[float, float, float]]  # any event
    near_end: dict[int, tuple[float, float, float]]  # a stop or a toggle
    near_start: dict[int, tuple[float, float, float]]  # a start
    recall: dict[str, dict[int, tuple[float, float]]]  # per kind of event
    purity: float  # of the discrete state (buttons, drawer, window) within clusters
    motion: tuple[float, float]
    distance: np.ndarray  # entry -> nearest event
    control_distance: np.ndarray  # random steps (one draw) -> nearest event


def measure(
    run: Run, events: Events, codes: np.ndarray, episodes: int, length: int, rng: np.random.Generator
) -> Measures:
    counts = entry_counts(run, episodes)
    return Measures(
        macro=macro_steps(run),
        per_episode=counts,
        near=near_shares(run, events, episodes, length, rng),
        near_end=near_shares(run, events, episodes, length, rng, events.end),
        near_start=near_shares(run, events, episodes, length, rng, ~events.end),
        recall=recall_shares(run, events, episodes, length, rng),
        motion=motion_share(run, events, episodes, length, rng),
        purity=purity(run.labels, codes, run.n_clusters),
        distance=nearest_distance(run.entry_episode, run.entry_step, events.episode, events.step, length),
        control_distance=nearest_distance(*random_steps(counts, length, rng), events.episode, events.step, length),
    )


def end_intervals(events: Events) -> np.ndarray:
    """Steps between consecutive end events (stops, toggles) of one episode: the data's span of a sub-task."""
    ends = events.end
    ep, st = events.episode[ends], events.step[ends]
    same = ep[1:] == ep[:-1]
    return (st[1:] - st[:-1])[same]


def coverage(events: Events, episodes: int, length: int, k: int) -> float:
    """Share of all steps within +-k of an event (the expected near-event share of uniformly random steps)."""
    grid = np.repeat(np.arange(episodes), length), np.tile(np.arange(length), episodes)
    return float(np.mean(nearest_distance(*grid, events.episode, events.step, length) <= k))


def state_label(share: float, name: str, on: str, off: str) -> str:
    """`on` where at least MAJORITY of a region's steps are in state `name`, `off` where at most 1 - MAJORITY, else
    the name and the share."""
    if share >= MAJORITY:
        return on
    return off if share <= 1 - MAJORITY else f"{name} {pct(share)}"


def entry_context(events: Events, shape: tuple[int, int]) -> dict[str, np.ndarray]:
    """(E, T) masks of what happens at a step: each mover moves, a button toggled into this state, episode start."""
    toggled = np.zeros(shape, bool)
    sel = events.obj >= len(MOVERS)
    toggled[events.episode[sel], events.step[sel]] = True
    first = np.zeros(shape, bool)
    first[:, 0] = True
    return {**{m: events.moving[i] for i, m in enumerate(MOVERS)}, "toggle": toggled, "step 0": first}


def region_rows(run: Run, scene: Scene, events: Events, top: int) -> list[str]:
    """Markdown rows: the `top` regions by entries, with the task state of the steps in that cluster (as shares and as
    a label), and what happens at its entries."""
    e, t = scene.shape
    labels = run.labels.reshape(e, t)
    cube, buttons = scene.cube[:, :t], scene.buttons[:, :t]
    drawer_open = scene.drawer[:, :t] < DRAWER_OPEN_BELOW
    window_open = scene.window[:, :t] > WINDOW_OPEN_ABOVE
    context = entry_context(events, (e, t))
    counts = np.bincount(run.entry_region, minlength=run.n_clusters)
    lines = []
    for r in np.argsort(-counts, kind="stable")[:top]:
        at = labels == r
        entries = run.entry_region == r
        ep, st = run.entry_episode[entries], run.entry_step[entries]
        shares = {name: float(mask[ep, st].mean()) for name, mask in context.items()}
        none = float((~np.any([mask[ep, st] for mask in context.values()], axis=0)).mean())
        happens = ", ".join(f"{name} {pct(v)}" for name, v in shares.items() if v >= SHOWN_FROM)
        b0, b1 = buttons[at][:, 0].mean(), buttons[at][:, 1].mean()
        drawer, window = drawer_open[at].mean(), window_open[at].mean()
        xyz, lifted = cube[at].mean(axis=0), (cube[at][:, 2] > CUBE_LIFTED_ABOVE).mean()
        label = "; ".join(
            [
                state_label(b0, "b0 unlocked", "b0 unlocked", "b0 locked"),
                state_label(b1, "b1 unlocked", "b1 unlocked", "b1 locked"),
                state_label(drawer, "drawer open", "drawer open", "drawer closed"),
                state_label(window, "window open", "window open", "window closed"),
                state_label(
                    lifted, "cube lifted", f"cube lifted (z {xyz[2]:.2f})", f"cube down at ({xyz[0]:.2f}, {xyz[1]:.2f})"
                ),
            ]
        )
        lines.append(
            f"| {r} | {counts[r]} | {len(np.unique(ep))} | {pct(at.mean())} | {pct(b0)} | {pct(b1)} | "
            f"{pct(drawer)} | {pct(window)} | ({xyz[0]:.2f}, {xyz[1]:.2f}, {xyz[2]:.3f}) | {pct(lifted)} | "
            f"{label} | {happens + '; ' if happens else ''}none of these {pct(none)} |"
        )
    return lines


def lifted_regions(run: Run, scene: Scene) -> tuple[int, float]:
    """(regions whose steps have the cube lifted in at least half of them, their share of all entries)."""
    e, t = scene.shape
    lifted = (scene.cube[:, :t, 2] > CUBE_LIFTED_ABOVE).ravel()
    share = np.bincount(run.labels, weights=lifted, minlength=run.n_clusters) / np.maximum(
        np.bincount(run.labels, minlength=run.n_clusters), 1
    )
    air = (share >= 0.5) & run.region_mask
    return int(air.sum()), float(np.isin(run.entry_region, np.flatnonzero(air)).mean())


def timeline_figure(scene: Scene, events: Events, runs_: list[Run], length: int, path: Path) -> Path:
    """Task features of TIMELINE_EPISODES over their first TIMELINE_STEPS steps, motion shaded, events as vertical
    lines (solid: stop/toggle, dotted: start), and below them the region entries of every feature set."""
    cols = len(TIMELINE_EPISODES)
    fig = Figure(figsize=(8 * cols, 11))
    axes = fig.subplots(4, cols, sharex=True, squeeze=False, gridspec_kw={"height_ratios": [2, 1.5, 1, 1.6]})
    steps = np.arange(TIMELINE_STEPS + 1)
    for c, ep in enumerate(TIMELINE_EPISODES):
        col = axes[:, c]
        for i, axis in enumerate("xyz"):
            col[0].plot(steps, scene.cube[ep, : TIMELINE_STEPS + 1, i], lw=1, label=f"cube {axis}")
        col[1].plot(steps, scene.drawer[ep, : TIMELINE_STEPS + 1], lw=1, label="drawer")
        col[1].plot(steps, scene.window[ep, : TIMELINE_STEPS + 1], lw=1, label="window")
        for b in range(2):
            col[2].step(steps, scene.buttons[ep, : TIMELINE_STEPS + 1, b] + 1.5 * b, where="post", lw=1)
        col[2].set_yticks([0, 1, 1.5, 2.5], ["b0 locked", "b0 unlocked", "b1 locked", "b1 unlocked"], fontsize=7)
        ticks = []
        for j, run in enumerate(runs_):
            sel = (run.entry_episode == ep) & (run.entry_step <= TIMELINE_STEPS)
            col[3].eventplot(
                run.entry_step[sel], lineoffsets=j, linelengths=0.8, linewidths=1.2, colors=f"C{j}", zorder=3
            )
            ticks.append(f"{run.name} ({int(sel.sum())})")
        col[3].set_yticks(range(len(runs_)), ticks, fontsize=7)
        col[3].set_ylim(-0.6, len(runs_) - 0.4)
        col[3].invert_yaxis()
        moving = events.moving[:, ep, :TIMELINE_STEPS].any(axis=0)
        _, start, stop = runs(moving[None])
        sel = (events.episode == ep) & (events.step <= TIMELINE_STEPS)
        for ax in col:
            for a, b in zip(start, stop):
                ax.axvspan(a, b, color="0.85", lw=0, zorder=0)
            for s, end in zip(events.step[sel], events.end[sel]):
                ax.axvline(s, color="0.55", lw=0.5, ls="-" if end else ":", zorder=1)
        col[0].set_title(f"episode {ep}, steps 0-{TIMELINE_STEPS} of {length}", fontsize=9)
        col[0].set_ylabel("cube (m)")
        col[1].set_ylabel("slide (m)")
        col[3].set_xlabel("step (grey: a cube, the drawer or the window moves; lines: events)")
        col[0].legend(fontsize=7, loc="upper right")
        col[1].legend(fontsize=7, loc="upper right")
        col[3].set_xlim(0, TIMELINE_STEPS)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    return path


def distances_figure(runs_: list[Run], measures: list[Measures], events: Events, path: Path) -> Path:
    """(a) share of entries at each distance from the nearest event, control dashed; (b) the TE macro-step's
    distribution per feature set, with the interval between consecutive end events for reference."""
    fig = Figure(figsize=(13, 4.5))
    left, right = fig.subplots(1, 2)
    bins = np.arange(HIST_MAX + 2)
    for j, (run, m) in enumerate(zip(runs_, measures)):
        share = np.bincount(np.minimum(m.distance, HIST_MAX + 1), minlength=HIST_MAX + 2)[: HIST_MAX + 1]
        control = np.bincount(np.minimum(m.control_distance, HIST_MAX + 1), minlength=HIST_MAX + 2)[: HIST_MAX + 1]
        left.plot(bins[:-1], share / len(m.distance), color=f"C{j}", label=run.name)
        left.plot(bins[:-1], control / len(m.control_distance), color=f"C{j}", ls="--", lw=0.8)
        macro = np.sort(m.macro)
        right.plot(macro, np.arange(1, len(macro) + 1) / len(macro), color=f"C{j}", label=run.name)
    reference = np.sort(end_intervals(events))
    right.plot(reference, np.arange(1, len(reference) + 1) / len(reference), color="k", ls="--", label="end events")
    left.set_xlabel("steps from an entry to the nearest sub-task event (dashed: random steps)")
    left.set_ylabel("share of entries")
    left.legend(fontsize=8)
    right.set_xscale("log")
    right.set_xlabel("TE macro-step: steps between consecutive entries (log)")
    right.set_ylabel("cumulative share")
    right.legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    return path


def git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()


def provenance(seconds: float) -> list[str]:
    """Command, revision, tree state, versions, machine."""
    niceness = os.nice(0)
    command = f"{f'nice -n {niceness} ' if niceness else ''}.venv/bin/python {' '.join(sys.argv)}"
    changed = git("status", "--porcelain", "--", "algorithms/rdhrl", "algorithms/common", "suites/manipspace.py")
    versions = ", ".join(f"{p} {importlib.metadata.version(p)}" for p in PACKAGES)
    lock = lock_status()
    return [
        f"Command: `{command}` (from the repository root), {seconds / 60:.1f} min on {os.cpu_count()} cores shared "
        "with training jobs.",
        f"Revision: `{git('rev-parse', '--short', 'HEAD')}`; uncommitted paths among the TRE code and the suite "
        f"(`git status --porcelain`): {', '.join(f'`{c}`' for c in changed.splitlines()) or 'none'}.",
        f"Python {sys.version.split()[0]}; {versions}; locked set: {lock['locked']}"
        + (f" (differs: {', '.join(lock['differs'])})" if lock["differs"] else "")
        + ".",
    ]


def share_cell(x: tuple[float, float, float]) -> str:
    return f"{pct(x[0])} vs {pct(x[1])} ± {100 * x[2]:.1f}"


def report(
    dataset: GoalDataset,
    events: Events,
    scene: Scene,
    runs_: list[Run],
    measures: list[Measures],
    dropped: list[str],
    figures: list[Path],
    seconds: float,
) -> str:
    e, t = fixed_length(dataset)
    default = next(r for r in runs_ if r.name == DEFAULT)
    config = get_algorithm(ALGO).config(PROFILE, SUITE.algo_overrides(TASK, ALGO))
    max_samples = inspect.signature(cluster_states).parameters["max_samples"].default
    codes = discrete_state(scene)
    air, air_entries = lifted_regions(default, scene)
    lines = [
        "# TRE's features on manipspace: transition regions of scene-play",
        "",
        "Written by `reports/manipspace-regions.py`; every number below is measured by it.",
        "",
        *provenance(seconds),
        "",
        "## Setup",
        "",
        f"* Data: `{TASK}` at profile `{PROFILE}` (`SUITE.dataset`), {dataset.size} transitions, {e} episodes of {t}.",
        f"* TRE: the registry's `{ALGO}` `prepare`, config = the plugin's `{PROFILE}` profile, the suite's settings "
        "for the task, then `cluster_features` through the plugin's override function: "
        f"N = {config.n_clusters}, min_future_clusters = {config.min_future_clusters}, tre_seed = {config.tre_seed}, "
        f"H (waysteps) = {config.waysteps}.",
        f"* K-Means (`cluster_states`' defaults, as `prepare` calls it): mini-batch K-Means (batch {MINIBATCH_SIZE}, "
        f"n_init {N_INIT}) fitted on a seeded uniform sample of {max_samples} of the {dataset.size} rows "
        "(without replacement), then every row assigned to its nearest centroid. No other subsampling here.",
        f"* Feature sets run: {', '.join(f'`{r.name}` ({r.dims} dims)' for r in runs_)}. Left out: "
        + "; ".join(dropped)
        + ".",
        "* Region entries: the skeleton's entry steps (`extract_skeletons` on prepare's labels and Z): the first "
        "step of each visit to a region. TE macro-step: steps between consecutive entries of one episode.",
        "",
        "## Sub-task events (read off the data)",
        "",
        "The dataset keeps `qpos`, `qvel` and `button_states`, not the oracle's targets, so events come from the "
        f"task state (the suite's `task` dims, turned into metres with OGBench's observation scalers): an object "
        f"(cube, drawer, window) moves at step t when its displacement from state t to t+1 exceeds {MOVE_M * 1000:g} "
        f"mm; runs of motion of one object separated by at most {GAP_STEPS} still steps are merged, runs shorter "
        f"than {MIN_RUN} steps dropped. A *start* is the last still state before a run, a *stop* the first still "
        "state after it, a *toggle* the first state with a button's new lock state; stops and toggles are *end* "
        "events. Events at step 0 or at the episode's last state are not counted.",
        "",
        "| object | starts / episode | ends / episode | steps moving |",
        "|---|---:|---:|---:|",
    ]
    for i, name in enumerate(OBJECTS):
        of = events.obj == i
        moving = pct(events.moving[i].mean()) if i < len(MOVERS) else "-"
        lines.append(f"| {name} | {np.sum(of & ~events.end) / e:.2f} | {np.sum(of & events.end) / e:.2f} | {moving} |")
    gaps = end_intervals(events)
    lines += [
        "",
        f"{len(events.step)} events, {len(events.step) / e:.1f} per episode; {np.sum(events.end) / e:.1f} end events "
        f"per episode; steps between consecutive end events of an episode: median (quartiles) {quartiles(gaps)}. "
        f"Share of all steps within ±k of an event: "
        + ", ".join(f"k = {k}: {pct(coverage(events, e, t, k))}" for k in WINDOWS)
        + f"; steps where a cube, the drawer or the window moves: {pct(events.moving.any(axis=0).mean())}.",
        "",
        "## Regions and the TE macro-step per feature set",
        "",
        "| cluster_features | dims | N | regions Z | entries | of them at an episode's step 0 | "
        "entries / episode, mean; median (quartiles) | "
        "TE macro-step, median (quartiles); mean | steps with a next entry | with another region's entry >= H ahead "
        "| discrete-state purity | prepare (s) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r, m in zip(runs_, measures):
        lines.append(
            f"| `{r.name}` | {r.dims} | {r.n_clusters} | {r.n_regions} | {len(r.entry_step)} | "
            f"{int(np.sum(r.entry_step == 0))} | "
            f"{m.per_episode.mean():.1f}; {quartiles(m.per_episode)} | {quartiles(m.macro)}; {m.macro.mean():.1f} | "
            f"{pct(r.has_next)} | {pct(r.far_valid)} | {pct(m.purity)} | {r.seconds:.0f} |"
        )
    lines += [
        "",
        "Discrete-state purity: the share of steps whose discrete state (the two buttons' lock states, drawer open "
        f"(< {DRAWER_OPEN_BELOW} m) or not, window open (> {WINDOW_OPEN_ABOVE} m) or not: 16 values) is the most "
        "common one of their cluster. For reference, the most common discrete state of the data holds "
        f"{pct(np.bincount(codes.ravel(), minlength=16).max() / codes.size)} of all steps.",
        "",
        "## Where entries fall",
        "",
        f"Share of entries within ±k steps of a sub-task event, vs the same share for uniformly random steps (as many "
        f"per episode as the feature set has entries; mean ± sd over {CONTROL_DRAWS} draws, seed {SEED}); lift = "
        "the ratio. Recall: share of events with an entry within ±k. In motion: share of entries at a step where a "
        "cube, the drawer or the window moves. Random columns: the mean over the draws.",
        "",
        "| cluster_features | "
        + " | ".join(f"within ±{k} of an event: entries vs random | lift ±{k}" for k in WINDOWS)
        + " | "
        + " | ".join(f"events with an entry within ±{k} (random)" for k in WINDOWS)
        + " | entries in motion (random) |",
        "|---|" + "---:|" * (3 * len(WINDOWS) + 1),
    ]
    for r, m in zip(runs_, measures):
        near = " | ".join(f"{share_cell(m.near[k])} | {m.near[k][0] / m.near[k][1]:.2f}" for k in WINDOWS)
        recall = " | ".join(f"{pct(m.recall['all'][k][0])} ({pct(m.recall['all'][k][1])})" for k in WINDOWS)
        lines.append(f"| `{r.name}` | {near} | {recall} | {pct(m.motion[0])} ({pct(m.motion[1])}) |")
    lines += [
        "",
        "By kind of event (entries vs random, mean ± sd):",
        "",
        "| cluster_features | "
        + " | ".join(f"within ±{k} of an end (stop, toggle) | within ±{k} of a start" for k in WINDOWS)
        + " |",
        "|---|" + "---:|" * (2 * len(WINDOWS)),
    ]
    for r, m in zip(runs_, measures):
        cells = " | ".join(f"{share_cell(m.near_end[k])} | {share_cell(m.near_start[k])}" for k in WINDOWS)
        lines.append(f"| `{r.name}` | {cells} |")
    k = WINDOWS[0]
    lines += [
        "",
        f"Recall by kind of event: the share of the events of a kind with an entry within ±{k} steps (random steps, "
        f"mean over {CONTROL_DRAWS} draws, in brackets).",
        "",
        "| event | per episode | " + " | ".join(f"`{r.name}`" for r in runs_) + " |",
        "|---|---:|" + "---:|" * len(runs_),
    ]
    for kind, of in event_kinds(events).items():
        cells = " | ".join(f"{pct(m.recall[kind][k][0])} ({pct(m.recall[kind][k][1])})" for m in measures)
        lines.append(f"| {kind} | {of.sum() / e:.2f} | {cells} |")
    lines += [
        "",
        f"## What the regions of `{DEFAULT}` are",
        "",
        f"The {TOP_REGIONS} regions with the most entries (of {default.n_regions}; {len(default.entry_step)} "
        "entries). Over the steps labelled with the region: the share with button 0 / button 1 unlocked, drawer open "
        f"(< {DRAWER_OPEN_BELOW} m), window open (> {WINDOW_OPEN_ABOVE} m), the cube's mean xyz (m) and the share "
        f"with the cube above {CUBE_LIFTED_ABOVE} m; reads as: each of these states where at least "
        f"{pct(MAJORITY)} of the region's steps are in it (its opposite where at most {pct(1 - MAJORITY)}, else the "
        "share). At entry: the share of its entries at which a cube, the drawer or the window moves, a button "
        f"toggled into its state, or the episode starts (listed from {pct(SHOWN_FROM)}), and at which none of these "
        "holds.",
        "",
        "| region | entries | episodes | steps | b0 unlocked | b1 unlocked | drawer open | window open | cube xyz | "
        "cube lifted | reads as | at entry |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---|---|",
        *region_rows(default, scene, events, TOP_REGIONS),
        "",
        f"Of all {default.n_regions} regions of `{DEFAULT}`, {air} have the cube lifted in at least half of their "
        f"steps; they take {pct(air_entries)} of the entries.",
        "",
        "## Figures",
        "",
        *[f"* `{p.relative_to(ROOT)}`" for p in figures],
        "",
        f"`{figures[0].name}`: episodes {', '.join(map(str, TIMELINE_EPISODES))}, steps 0-{TIMELINE_STEPS}: the "
        "cube's xyz, the drawer's and window's slide, the buttons' lock states, and the region entries of each "
        "feature set (its count in the window in brackets); grey bands: a cube, the drawer or the window moves; "
        f"vertical lines: end events (solid), starts (dotted). `{figures[1].name}`: left, the share of entries at "
        f"each distance (0-{HIST_MAX} steps) from the nearest event, one random-step draw dashed; right, the "
        "cumulative distribution of the TE macro-step per feature set and of the steps between consecutive end "
        "events (black, dashed).",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    started = time.perf_counter()
    rng = np.random.default_rng(SEED)
    dataset = SUITE.dataset(TASK, PROFILE)
    episodes, length = fixed_length(dataset)
    scene = scene_state(dataset)
    events = sub_task_events(scene)
    names, dropped = feature_sets(dataset)
    runs_ = []
    for name in names:
        runs_.append(run_tre(dataset, name, length))
        print(f"{name}: {runs_[-1].n_regions} regions, {len(runs_[-1].entry_step)} entries", flush=True)
    codes = discrete_state(scene)
    measures = [measure(r, events, codes, episodes, length, rng) for r in runs_]
    figures = [
        timeline_figure(scene, events, runs_, length, FIGURES / "manipspace-regions-timeline.png"),
        distances_figure(runs_, measures, events, FIGURES / "manipspace-regions-distances.png"),
    ]
    text = report(dataset, events, scene, runs_, measures, dropped, figures, time.perf_counter() - started)
    REPORT.write_text(text)
    print(f"wrote {REPORT.relative_to(ROOT)} and {', '.join(str(p.relative_to(ROOT)) for p in figures)}")


if __name__ == "__main__":
    main()
