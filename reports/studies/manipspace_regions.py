"""Which features RD-HRL's TRE should cluster on in manipspace: transition regions of scene-play per feature set.

Usage: nice -n 10 .venv/bin/python reports/studies/manipspace_regions.py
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
from pathlib import Path

import numpy as np
from regions_figures import distances_figure, timeline_figure
from regions_measures import (
    Measures,
    coverage,
    discrete_state,
    end_intervals,
    event_kinds,
    lifted_regions,
    measure,
    pct,
    quartiles,
    region_rows,
)
from regions_scene import (
    ALGO,
    CONTROL_DRAWS,
    CUBE_LIFTED_ABOVE,
    DEFAULT,
    DRAWER_OPEN_BELOW,
    FIGURES,
    GAP_STEPS,
    HIST_MAX,
    MAJORITY,
    MIN_RUN,
    MOVE_M,
    MOVERS,
    OBJECTS,
    PACKAGES,
    PROFILE,
    REPORT,
    ROOT,
    SEED,
    SHOWN_FROM,
    TASK,
    TIMELINE_EPISODES,
    TIMELINE_STEPS,
    TOP_REGIONS,
    WINDOW_OPEN_ABOVE,
    WINDOWS,
    Events,
    Run,
    Scene,
    feature_sets,
    fixed_length,
    run_tre,
    scene_state,
    sub_task_events,
)

from algorithms.common.transition_regions import MINIBATCH_SIZE, N_INIT, cluster_states
from harness.data.dataset import GoalDataset
from harness.environment import lock_status
from harness.registry import get_algorithm
from suites.manipspace import SUITE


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
        "Written by `reports/studies/manipspace_regions.py`; every number below is measured by it.",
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
