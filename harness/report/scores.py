"""One score per cell, the summary table (mean, std, seed counts) and the paper's bolding rule."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import pandas as pd

from harness.errors import HarnessError
from harness.report.columns import AXES, CELL, MODES, STATS, check_choice, measured_keys, ordered_keys, with_keys

BOLD_FRACTION = 0.97


def final_scores(rows: pd.DataFrame, mode: str = "final") -> pd.DataFrame:
    """One score per cell (task, algo, overrides, seed) from `load_results` rows.

    mode "final": the row with final == True (a cell without one: its largest step); "best": the maximum
    over the cell's evaluations (the earliest step reaching it); "mean": the mean over the cell's
    evaluations, i.e. the area under its learning curve over the evaluated span divided by that span
    (evaluations are evenly spaced), which credits learning early; its step is the final one.
    `finished` says whether the cell has a final row. Columns: task, algo, overrides, seed, score, step,
    finished, suite, profile, run_dir.
    """
    check_choice(mode, MODES, "mode")
    rows = rows.assign(final=rows["final"].astype(bool))
    rows = rows.assign(finished=rows.groupby(CELL)["final"].transform("any").astype(bool))
    by, ascending = (["score", "step"], [True, False]) if mode == "best" else (["final", "step"], [True, True])
    picked = rows.sort_values(by, ascending=ascending, kind="stable").groupby(CELL).tail(1)
    if mode == "mean":
        means = rows.groupby(CELL, as_index=False, dropna=False)["score"].mean()
        picked = picked.drop(columns="score").merge(means, on=CELL, how="left")
    columns = [*CELL, "score", "step", "finished", "suite", "profile", "run_dir"]
    return picked[columns].sort_values(CELL).reset_index(drop=True)


def _overrides_text(value: str | Sequence[Sequence[Any]]) -> str:
    """failed/<cell>.json stores overrides as [[key, value], ...]; rows store Cell.overrides_str."""
    return value if isinstance(value, str) else ",".join(f"{k}={v}" for k, v in value)


def _anti_join(frame: pd.DataFrame, other: pd.DataFrame) -> pd.DataFrame:
    if other.empty or frame.empty:
        return frame
    merged = frame.merge(other[CELL].drop_duplicates(), on=CELL, how="left", indicator=True)
    return merged[merged["_merge"] == "left_only"].drop(columns="_merge").reset_index(drop=True)


def failed_seeds(scores: pd.DataFrame, failures: pd.DataFrame | None) -> pd.DataFrame:
    """(task, algo, overrides, seed) of each failed cell that no run dir has finished."""
    if failures is None or failures.empty:
        return scores[CELL].iloc[:0]
    failed = failures.assign(overrides=failures["overrides"].map(_overrides_text))[CELL].drop_duplicates()
    return _anti_join(failed, scores[scores["finished"]]).reset_index(drop=True)


def drop_failed(scores: pd.DataFrame, failures: pd.DataFrame | None) -> pd.DataFrame:
    """`scores` without the failed seeds (their partial evaluations never count)."""
    return _anti_join(scores, failed_seeds(scores, failures))


def summary_table(
    scores: pd.DataFrame,
    rows_axis: str = "task",
    cols_axis: str = "algo",
    expected_seeds: int | None = None,
    failures: pd.DataFrame | None = None,
    algos: Sequence[str] | None = None,
) -> pd.DataFrame:
    """Mean, sample std (ddof=1), seed counts per (task, column) of `final_scores` output.

    Index: the `rows_axis` values ("task" or "algo" = column keys); columns: a MultiIndex (stat, value) with
    stat in STATS, so `table["mean"]` is the table of means. `algos` restricts to and orders the columns
    (default: alphabetical); within an algorithm, overrides sort numerically by value. n = seeds averaged;
    n_expected = `expected_seeds`, or (default) the number of distinct seeds seen in these scores and
    failures; n_failed / n_unfinished as in the module docstring.
    """
    if {rows_axis, cols_axis} != set(AXES):
        raise HarnessError(f"rows and columns must be 'task' and 'algo' (one each), not {rows_axis!r}/{cols_axis!r}")
    failed = failed_seeds(scores, failures)
    used = _anti_join(scores, failed)
    if algos is not None:
        used, failed = used[used["algo"].isin(algos)], failed[failed["algo"].isin(algos)]
    used, failed = with_keys(used), with_keys(failed)
    keys = ordered_keys(pd.concat([used, failed]), algos)
    if not keys:
        raise HarnessError("no scores to tabulate: none of the results belongs to the selected algorithms")
    tasks = sorted(set(used["task"]) | set(failed["task"]))
    expected = len(set(used["seed"]) | set(failed["seed"])) if expected_seeds is None else expected_seeds
    score = used.groupby(["task", "key"])["score"]
    cells = pd.DataFrame(
        {
            "mean": score.mean(),
            "std": score.std(ddof=1),
            "n": score.size(),
            "n_failed": failed.groupby(["task", "key"]).size(),
            "n_unfinished": used[~used["finished"]].groupby(["task", "key"]).size(),
        }
    )
    cells = cells.reindex(pd.MultiIndex.from_product([tasks, keys], names=["task", "algo"]))
    counts = ["n", "n_failed", "n_unfinished"]
    cells[counts] = cells[counts].fillna(0).astype(int)
    cells["n_expected"] = expected
    wide = cells.unstack("algo").reindex(columns=pd.MultiIndex.from_product([STATS, keys], names=["stat", "algo"]))
    wide.index.name = "task"
    return transpose_table(wide) if rows_axis == "algo" else wide


def transpose_table(table: pd.DataFrame) -> pd.DataFrame:
    """Swap the row axis and the column axis of a summary table (stats stay the top column level)."""
    stat_name, col_name = table.columns.names
    stats, cols = table.columns.get_level_values(0).unique(), table.columns.get_level_values(1).unique()
    out = table.stack(level=1, future_stack=True).unstack(level=0)
    columns = pd.MultiIndex.from_product([stats, table.index], names=[stat_name, table.index.name])
    return out.reindex(index=pd.Index(cols, name=col_name), columns=columns)


def bold_mask(means: pd.DataFrame) -> pd.DataFrame:
    """Bold every mean within 3% of its row's maximum, the paper's rule (Table 1: ">= 0.97*MAX").

    A cell is bold iff mean >= max - 0.03 * |max| (= 0.97 * max for a positive max, and 3% of the
    magnitude below it for a negative one), on unrounded means with a 1e-9 relative tolerance for float
    error. Hence all tied maxima are bold, and an all-zero row is all bold (0 >= 0.97 * 0). NaN cells are
    never bold and do not count in the maximum; an all-NaN row has no bold cell.
    """
    best = means.max(axis=1, skipna=True)
    threshold = best - (1 - BOLD_FRACTION) * best.abs() - 1e-9 * best.abs().clip(lower=1.0)
    return means.ge(threshold, axis=0) & means.notna()


def task_rows(table: pd.DataFrame) -> pd.DataFrame:
    """A summary table with tasks as its rows (transposed if its rows are the algorithms)."""
    return table if table.index.name == "task" else transpose_table(table)


def bold_cells(table: pd.DataFrame) -> pd.DataFrame:
    """`bold_mask` per task over the measured columns of a summary table (published ones never bold)."""
    means = task_rows(table)["mean"].astype(float)
    mask = bold_mask(means[measured_keys(means.columns)]).reindex(columns=means.columns, fill_value=False)
    return mask if table.index.name == "task" else mask.T
