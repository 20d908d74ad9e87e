"""`manipspace_regions.py`'s figures: the timeline of events and entries, the distances to events."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from regions_measures import Measures, end_intervals
from regions_scene import HIST_MAX, TIMELINE_EPISODES, TIMELINE_STEPS, Events, Run, Scene, runs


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
