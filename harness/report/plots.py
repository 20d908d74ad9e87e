"""Figures of a report (PNG and PDF): learning curves, aggregate intervals, per-task bars, sweeps."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import scipy.stats
from matplotlib.figure import Figure
from matplotlib.ticker import EngFormatter

from harness.errors import HarnessError
from harness.report.columns import (
    DISPLAY_NAMES,
    PUBLISHED,
    as_number,
    display_label,
    ordered_keys,
    parse_overrides,
    with_keys,
)
from harness.report.scores import task_rows

SCORE_AXIS = (-2.0, 102.0)  # the score's range, with room to see a line where every run scores 0 or 100


def _save(fig: Figure, out_dir: Path | str, name: str) -> list[Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.{ext}" for ext in ("png", "pdf")]
    for path in paths:  # no creation date in the PDF: a regenerated figure is byte-identical
        metadata = {"CreationDate": None} if path.suffix == ".pdf" else None
        fig.savefig(path, bbox_inches="tight", metadata=metadata)
    return paths


def _grid(n: int, width: float = 4.5, height: float = 3.5) -> tuple[Figure, list[Any]]:
    ncols = min(n, 3)
    nrows = -(-n // ncols)
    fig = Figure(figsize=(width * ncols, height * nrows))
    axes = list(fig.subplots(nrows, ncols, squeeze=False).ravel())
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes[:n]


def plot_learning_curves(
    rows: pd.DataFrame,
    out_dir: Path | str,
    names: Mapping[str, str] = DISPLAY_NAMES,
    value: str = "score",
    filename: str = "learning_curves",
) -> list[Path]:
    """`value` (the score, or a logged training metric "metric/NAME") vs training step, one panel per task,
    one line per column: mean over seeds and a t-based 95% CI band (none where a step has one seed), from
    every row (a failed seed's evaluations until it failed included); a score band is clipped to
    [0, 100]. Writes FILENAME.png and .pdf."""
    keyed = with_keys(rows)
    tasks = sorted(keyed["task"].unique())
    colors = {k: f"C{i % 10}" for i, k in enumerate(ordered_keys(keyed, None))}
    fig, axes = _grid(len(tasks))
    for ax, task in zip(axes, tasks):
        for key, curve in keyed[keyed["task"] == task].groupby("key"):
            stats = curve.groupby("step")[value].agg(["mean", "sem", "count"])
            half = stats["sem"].fillna(0.0) * scipy.stats.t.ppf(0.975, (stats["count"] - 1).clip(lower=1))
            low, high = stats["mean"] - half, stats["mean"] + half
            if value == "score":
                low, high = low.clip(lower=0.0), high.clip(upper=100.0)
            ax.plot(stats.index, stats["mean"], color=colors[key], label=display_label(key, names))
            ax.fill_between(stats.index, low, high, color=colors[key], alpha=0.2)
        ax.set(title=task, xlabel="training step", ylabel=value.removeprefix("metric/"))
        if value == "score":
            ax.set_ylim(*SCORE_AXIS)
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # 25k, 1M: long step numbers do not overlap
        ax.legend(fontsize="small")
    return _save(fig, out_dir, filename)


def plot_aggregate(
    intervals: pd.DataFrame, out_dir: Path | str, names: Mapping[str, str] = DISPLAY_NAMES
) -> list[Path]:
    """rliable-style interval plot of `aggregate_intervals`: per metric, a horizontal 95% CI bar and the
    point estimate per algorithm. Writes aggregate.png and .pdf."""
    metric_names = list(intervals["metric"].unique())
    fig = Figure(
        figsize=(3.0 * len(metric_names) + 1.5, 0.45 * intervals["algo"].nunique() + 1.2),
        layout="constrained",
    )
    axes = fig.subplots(1, len(metric_names), squeeze=False, sharey=True)[0]
    for ax, metric in zip(axes, metric_names):
        sub = intervals[intervals["metric"] == metric].reset_index(drop=True)
        y = -np.arange(len(sub))  # first algorithm on top
        colors = [f"C{i % 10}" for i in range(len(sub))]
        ax.barh(y, sub["ci_high"] - sub["ci_low"], left=sub["ci_low"], height=0.6, color=colors, alpha=0.6)
        ax.vlines(sub["estimate"], y - 0.3, y + 0.3, colors="black")
        ax.set(title=metric, xlabel="score")
    axes[0].set_yticks(y, [display_label(a, names) for a in sub["algo"]])
    return _save(fig, out_dir, "aggregate")


def plot_per_task_bars(
    table: pd.DataFrame, out_dir: Path | str, names: Mapping[str, str] = DISPLAY_NAMES
) -> list[Path]:
    """Grouped bars of a summary table: per task, mean ± std per column (published columns hatched).
    Writes per_task.png and .pdf."""
    table = task_rows(table)
    means, stds = table["mean"].astype(float), table["std"].astype(float).fillna(0.0)
    width = 0.8 / len(means.columns)
    x = np.arange(len(means.index))
    fig = Figure(figsize=(max(6.0, 0.6 * len(x) * len(means.columns)), 4.0))
    ax = fig.subplots()
    for i, key in enumerate(means.columns):
        ax.bar(
            x + (i - (len(means.columns) - 1) / 2) * width,
            means[key],
            width,
            yerr=stds[key],
            capsize=2,
            label=display_label(key, names),
            hatch="//" if key.endswith(PUBLISHED) else None,
        )
    ax.set_xticks(x, list(means.index), rotation=30, ha="right")
    ax.set(ylabel="score")
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return _save(fig, out_dir, "per_task")


def plot_sweep(
    scores: pd.DataFrame,
    algos: Sequence[str],
    key: str,
    out_dir: Path | str,
    names: Mapping[str, str] = DISPLAY_NAMES,
) -> list[Path]:
    """Score vs the value of override `key` (e.g. n_clusters, waysteps) of each of `algos`' runs (Fig. 3
    sets HIQL and RD-HRL side by side): one line per (algorithm, task), mean ± std over seeds. Writes
    sweep_<algo>[-<algo>...]_<key>.png and .pdf."""
    mine = scores[scores["algo"].isin(algos)]
    values = [as_number(parse_overrides(o).get(key, "")) for o in mine["overrides"]]
    mine = mine.assign(value=values).dropna(subset=["value"])
    if mine.empty:
        raise HarnessError(f"no {' or '.join(algos)} result has a numeric value for override {key!r}")
    fig = Figure(figsize=(5.0, 3.5))
    ax = fig.subplots()
    one_task = mine["task"].nunique() == 1
    for algo in algos:
        for task, sub in mine[mine["algo"] == algo].groupby("task"):
            stats = sub.groupby("value")["score"].agg(["mean", "std"])
            name = names.get(algo, algo)
            label = task if len(algos) == 1 else name if one_task else f"{name}: {task}"
            ax.errorbar(stats.index, stats["mean"], yerr=stats["std"].fillna(0.0), marker="o", capsize=3, label=label)
    shown = [a for a in algos if a in set(mine["algo"])]
    title = ", ".join(names.get(a, a) for a in shown) + (
        f": {mine['task'].iloc[0]}" if one_task and len(algos) > 1 else ""
    )
    ax.set(xlabel=key, ylabel="score", title=title, ylim=SCORE_AXIS)
    ax.set_xticks(sorted(mine["value"].unique()))  # the swept values, not fractions between them
    ax.legend(fontsize="small")
    return _save(fig, out_dir, f"sweep_{'-'.join(algos)}_{key}")
