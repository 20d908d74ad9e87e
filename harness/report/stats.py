"""rliable statistics: aggregate IQM/mean intervals, probability of improvement, paired t-tests; their tables."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np
import pandas as pd
import scipy.stats
from rliable import library as rly
from rliable import metrics

from harness.errors import HarnessError
from harness.report.columns import display_label, ordered_keys, with_keys
from harness.report.render import Grid


@contextmanager
def _seeded(seed: int) -> Iterator[None]:
    """rliable's bootstraps draw from NumPy's global RNG: seed it for the call, then restore it."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def _common_tasks(keyed: pd.DataFrame, keys: Sequence[str]) -> list[str]:
    per_key = [set(keyed.loc[keyed["key"] == k, "task"]) for k in keys]
    return sorted(set.intersection(*per_key)) if per_key else []


def score_matrices(scores: pd.DataFrame, keys: Sequence[str]) -> tuple[dict[str, np.ndarray], list[str]]:
    """rliable's input: column key -> array (num_runs, num_tasks) over the tasks every key has.

    rliable needs the same number of runs on every task of an algorithm: a key with unequal seed counts
    uses its smallest per-task count, taking the lowest seed ids on each task.
    """
    keyed = with_keys(scores)
    tasks = _common_tasks(keyed, keys)
    if not tasks:
        raise HarnessError(f"no task has scores for every one of {', '.join(keys) or '(no columns)'}")
    matrices = {}
    for key in keys:
        mine = keyed[keyed["key"] == key].sort_values("seed")
        per_task = [mine.loc[mine["task"] == t, "score"].to_numpy(dtype=float) for t in tasks]
        runs = min(map(len, per_task))
        matrices[key] = np.stack([s[:runs] for s in per_task], axis=1)
    return matrices, tasks


def aggregate_intervals(scores: pd.DataFrame, algos: Sequence[str], reps: int = 2000, seed: int = 0) -> pd.DataFrame:
    """IQM and mean over all runs and tasks, with rliable's stratified-bootstrap 95% percentile CIs.

    `algos` are column keys (an algorithm, or "algo[overrides]"). One line per (algo, metric): estimate,
    ci_low, ci_high, runs (per task, see `score_matrices`), tasks.
    """
    matrices, tasks = score_matrices(scores, algos)
    names = ("IQM", "Mean")

    def aggregate(x: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_iqm(x), metrics.aggregate_mean(x)])

    with _seeded(seed):
        point, interval = rly.get_interval_estimates(matrices, aggregate, reps=reps)
    return pd.DataFrame(
        [
            {
                "algo": k,
                "metric": m,
                "estimate": point[k][i],
                "ci_low": interval[k][0, i],
                "ci_high": interval[k][1, i],
                "runs": matrices[k].shape[0],
                "tasks": len(tasks),
            }
            for k in algos
            for i, m in enumerate(names)
        ]
    )


def probability_of_improvement(
    scores: pd.DataFrame,
    algo_x: str,
    baselines: Sequence[str] | None = None,
    reps: int = 2000,
    seed: int = 0,
) -> pd.DataFrame:
    """rliable's P(X > Y): per task the probability that a run of X beats a run of Y (ties count 0.5),
    averaged over the tasks all compared columns have; 95% stratified-bootstrap CIs. One line per baseline.
    Default baselines: every other column of `scores`."""
    if baselines is None:
        baselines = [k for k in ordered_keys(scores, None) if k != algo_x]
    matrices, tasks = score_matrices(scores, [algo_x, *baselines])
    pairs = {b: [matrices[algo_x], matrices[b]] for b in baselines}
    with _seeded(seed):
        point, interval = rly.get_interval_estimates(pairs, metrics.probability_of_improvement, reps=reps)
    return pd.DataFrame(
        [
            {
                "algo_x": algo_x,
                "baseline": b,
                "estimate": float(point[b]),
                "ci_low": float(interval[b][0, 0]),
                "ci_high": float(interval[b][1, 0]),
                "tasks": len(tasks),
            }
            for b in baselines
        ]
    )


def _paired_line(task: str, a: str, b: str, pair: pd.DataFrame) -> dict[str, Any]:
    diff = pair["a"] - pair["b"]
    low = high = p = np.nan
    if len(pair) > 1 and diff.nunique() == 1:  # no spread: the CI is the point, the test is undefined
        low = high = diff.iloc[0]
    elif len(pair) > 1:
        test = scipy.stats.ttest_rel(pair["a"], pair["b"])
        (low, high), p = test.confidence_interval(0.95), test.pvalue
    return {
        "task": task,
        "a": a,
        "b": b,
        "pairs": len(pair),
        "mean_diff": diff.mean(),
        "sd_diff": diff.std(ddof=1),
        "ci_low": low,
        "ci_high": high,
        "p_value": p,
    }


POOLED = "all tasks (pooled pairs)"


def paired_comparison(scores: pd.DataFrame, a: str, b: str) -> pd.DataFrame:
    """Per task, the mean difference a - b over seeds both have (paired by seed id), with the 95% CI and
    p-value of a paired t-test (scipy.stats.ttest_rel); with more than one task, a last line (task `POOLED`)
    tests every (task, seed) pair together. sd_diff: the differences' sample std (ddof=1). Fewer than 2 pairs: CI,
    p and sd_diff are NaN; identical differences: the CI is that difference and p is NaN."""
    keyed = with_keys(scores).set_index(["task", "seed"])
    pairs = pd.concat(
        {"a": keyed.loc[keyed["key"] == a, "score"], "b": keyed.loc[keyed["key"] == b, "score"]},
        axis=1,
        join="inner",
    )
    if pairs.empty:
        raise HarnessError(f"no (task, seed) has scores for both {a!r} and {b!r}")
    lines = [_paired_line(task, a, b, pair) for task, pair in pairs.groupby(level="task")]
    if len(lines) > 1:
        lines.append(_paired_line(POOLED, a, b, pairs))
    return pd.DataFrame(lines)


def _interval(estimate: float, low: float, high: float, decimals: int) -> str:
    """Estimate and CI as "85.3 [80.1, 90.2]"; just the estimate without an interval (one pair)."""
    if np.isnan(low):
        return f"{estimate:.{decimals}f}"
    return f"{estimate:.{decimals}f} [{low:.{decimals}f}, {high:.{decimals}f}]"


def _aggregate_grid(intervals: pd.DataFrame, names: Mapping[str, str], reps: int, unfinished: int) -> Grid:
    est = intervals.set_index(["algo", "metric"])
    body = [
        [display_label(k, names), str(est.loc[(k, "IQM"), "runs"])]
        + [_interval(*est.loc[(k, m), ["estimate", "ci_low", "ci_high"]], 1) for m in ("IQM", "Mean")]
        for k in intervals["algo"].unique()
    ]
    caption = (
        f"Aggregate over the {intervals['tasks'].iloc[0]} tasks every column has (rliable): IQM = 25% "
        f"trimmed mean over all runs and tasks; 95% stratified-bootstrap percentile CIs, {reps} resamples. "
        "A column with unequal seed counts uses its smallest per-task count (lowest seed ids)."
    )
    if unfinished:  # a still-running cell's latest score is not a result: these statistics leave it out
        caption += f" Finished cells only: {unfinished} unfinished cell(s) (†) left out of these statistics."
    return caption, ["algo", "runs per task", "IQM (95% CI)", "Mean (95% CI)"], body


def _improvement_grid(poi: pd.DataFrame, names: Mapping[str, str]) -> Grid:
    body = [
        [
            f"P({display_label(r.algo_x, names)} > {display_label(r.baseline, names)})",
            _interval(r.estimate, r.ci_low, r.ci_high, 2),
        ]
        for r in poi.itertuples()
    ]
    caption = (
        "Probability of improvement (rliable): P(X > Y) = mean over tasks of the probability that a run "
        "of X scores higher than a run of Y (ties count 0.5); 95% stratified-bootstrap CIs."
    )
    return caption, ["comparison", "P(X > Y) (95% CI)"], body


def _paired_grid(paired: pd.DataFrame, names: Mapping[str, str]) -> Grid:
    a, b = (display_label(paired[c].iloc[0], names) for c in ("a", "b"))
    body = [
        [
            r.task,
            str(r.pairs),
            _interval(r.mean_diff, r.ci_low, r.ci_high, 1),
            "–" if np.isnan(r.p_value) else f"{r.p_value:.3g}",
        ]
        for r in paired.itertuples()
    ]
    caption = (
        f"Paired difference {a} − {b} per task, seeds paired by seed id; 95% CI and p-value of a paired "
        "t-test (scipy.stats.ttest_rel)."
    )
    return caption, ["task", "pairs", "mean difference (95% CI)", "p"], body


def stats_grids(
    clean: pd.DataFrame,
    keys: list[str],
    comparison: tuple[str, str] | None,
    names: Mapping[str, str],
    reps: int,
) -> tuple[list[Grid], pd.DataFrame | None]:
    """The statistics tables of a report over its finished cells, for the columns that have one (none if no
    task has every such column), and the aggregate intervals.

    Aggregate IQM/mean for every column; with the preset's (x, y) comparison present, P(x > each other
    column) and the paired x - y differences too. Unfinished cells (no final evaluation yet) are left out
    and counted in the aggregate's caption: their scores are the table's († marked), not a result to test."""
    finished = clean[clean["finished"]]
    keyed = with_keys(finished)
    keys = [k for k in keys if (keyed["key"] == k).any()]  # a column with no finished cell has no statistics
    if not _common_tasks(keyed, keys):
        return [], None
    intervals = aggregate_intervals(finished, keys, reps=reps)
    grids = [_aggregate_grid(intervals, names, reps, int((~clean["finished"]).sum()))]
    if comparison is not None and set(comparison) <= set(keys):
        x, y = comparison
        poi = probability_of_improvement(finished, x, [k for k in keys if k != x], reps=reps)
        grids += [_improvement_grid(poi, names), _paired_grid(paired_comparison(finished, x, y), names)]
    return grids, intervals
