"""`render_report`: the report of run dirs for the CLI, from a preset's table, statistics, metrics and plots;
`ReportOptions`: what it shows, built once (by the CLI from its flags)."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from harness.errors import HarnessError
from harness.paper import Preset, find_preset
from harness.report.columns import (
    AXES,
    DISPLAY_NAMES,
    FORMATS,
    MODES,
    as_number,
    check_choice,
    display_label,
    measured_keys,
    ordered_keys,
    parse_overrides,
    with_keys,
)
from harness.report.plots import plot_aggregate, plot_learning_curves, plot_per_task_bars, plot_sweep
from harness.report.provenance import check_same_data, data_by_cell, provenance
from harness.report.reference import add_reference, reference_caption, reference_source, stand_ins
from harness.report.render import Grid, comment, render_grid, render_table, report_caption, to_csv
from harness.report.scores import drop_failed, final_scores, summary_table, task_rows
from harness.report.stats import stats_grids
from harness.results import RunSource, load_failures, load_results, run_source


@dataclass(frozen=True)
class ReportOptions:
    """What `render_report` shows; a format, mode or rows axis it does not know is a one-line HarnessError here.

    fmt: "markdown", "latex" or "csv" (csv: the table only). preset: the name of a registered paper's preset
    (`harness.paper`); NAME:ALGO for a sweep preset (the columns are one algorithm's overrides). algos: the
    table's algorithms, in column order (`--algos`); None: the preset's, then every other algorithm the results
    hold, by name (a sweep preset: its one algorithm). mode: a run's score (`MODES`). rows_axis: "task" or
    "algo". reference: published columns: "paper" for the preset's own paper, or a registered paper's name
    such as "ogbench". plots_dir: where figures go (PNG and PDF). stats: the rliable statistics (not in csv);
    reps: their bootstrap resamples. names: algorithm -> shown name (default: their `display_name`).
    metrics: a table of those logged training metrics at the final evaluation. curves: a table per task of
    the score at every evaluation step. goals: a table per task of each evaluation goal's final success.
    costs: a table of what each cell cost (time per phase). tasks: only those tasks' rows. allow_mixed_data:
    pool cells of one task and column that were trained on different data (refused by default; cells whose
    data were not recorded are never refused).
    """

    fmt: str = "markdown"
    preset: str = "main"
    algos: tuple[str, ...] | None = None
    mode: str = "final"
    rows_axis: str = "task"
    reference: str | None = None
    plots_dir: Path | None = None
    stats: bool = True
    reps: int = 2000
    names: Mapping[str, str] = field(default_factory=lambda: DISPLAY_NAMES)
    metrics: tuple[str, ...] = ()
    curves: bool = False
    goals: bool = False
    costs: bool = False
    tasks: tuple[str, ...] | None = None
    allow_mixed_data: bool = False

    def __post_init__(self) -> None:
        check_choice(self.fmt, FORMATS, "format")
        check_choice(self.mode, MODES, "mode")
        check_choice(self.rows_axis, AXES, "rows axis")


def _swept_algo(name: str, scores: pd.DataFrame) -> str:
    """The one algorithm run with several overrides, the columns of sweep preset `name` given without ALGO."""
    counts = scores.groupby("algo")["overrides"].nunique()
    swept = sorted(counts[counts > 1].index)
    if len(swept) != 1:
        raise HarnessError(
            f"preset {name} needs exactly one algorithm run with several overrides, found "
            f"{', '.join(swept) or 'none'}; name it with --preset {name}:ALGO"
        )
    return swept[0]


def _table_algos(
    preset: str, scores: pd.DataFrame, algos: Sequence[str] | None = None, tasks: Sequence[str] | None = None
) -> tuple[str, Preset, list[str]]:
    """(preset name, the preset, the table's algorithms in column order) for `final_scores` output.

    `algos` (`--algos`): those, in that order; one the scores do not hold is a one-line HarnessError naming
    what they hold (`tasks`: the tasks they were restricted to, for the message). Otherwise a preset that
    names its columns (`Preset.algos`) shows them in its order, then every other algorithm of the scores,
    by name; a sweep preset (`Preset.algos` None) shows one algorithm's overrides: ALGO of "NAME:ALGO", or
    the one algorithm run with several overrides."""
    name, _, algo = preset.partition(":")
    chosen = find_preset(name)[1]
    if chosen.algos is not None and algo:
        raise HarnessError(f"only a sweep preset takes an algorithm (NAME:ALGO), not {preset!r}")
    held = sorted(scores["algo"].unique())
    if algos is not None:
        unknown = [a for a in algos if a not in held]
        if unknown:
            where = f" on {', '.join(tasks)}" if tasks is not None else ""
            raise HarnessError(
                f"--algos names {', '.join(unknown)}, which the run dirs do not hold{where}; "
                f"they hold {', '.join(held)}"
            )
        return name, chosen, list(algos)
    if chosen.algos is None:
        return name, chosen, [algo or _swept_algo(name, scores)]
    return name, chosen, [*chosen.algos, *(a for a in held if a not in chosen.algos)]


def check_metrics(rows: pd.DataFrame, metrics: Sequence[str]) -> None:
    """A HarnessError naming the logged metrics where one of `metrics` is in no row."""
    missing = [m for m in metrics if f"metric/{m}" not in rows.columns]
    if missing:
        known = sorted(c.removeprefix("metric/") for c in rows.columns if c.startswith("metric/"))
        raise HarnessError(f"no training metric {', '.join(missing)} in these rows; logged: {', '.join(known)}")


def _columns_of_tasks(frame: pd.DataFrame, algos: Sequence[str]) -> Iterator[tuple[str, str, pd.DataFrame]]:
    """(task, column key, its rows) for every task (sorted) and column, columns in the tables' order:
    by `algos`, then each algorithm's overrides numerically (so N=100 comes after N=20)."""
    keyed = with_keys(frame)
    for task, of_task in keyed.groupby("task", sort=True):
        for key in ordered_keys(of_task, algos):
            yield task, key, of_task[of_task["key"] == key]


def metrics_grid(
    rows: pd.DataFrame, algos: Sequence[str], metrics: Sequence[str], names: Mapping[str, str] = DISPLAY_NAMES
) -> Grid:
    """(caption, header, body) of the training metrics logged with each cell's final evaluation
    (the mean over the last chunk of updates): mean ± std over seeds per (task, column)."""
    check_metrics(rows, metrics)
    final = rows[rows["final"].astype(bool) & rows["algo"].isin(algos)]
    body = []
    for task, key, group in _columns_of_tasks(final, algos):
        if group[[f"metric/{m}" for m in metrics]].isna().all().all():
            continue  # an algorithm that does not log these metrics
        cells = []
        for m in metrics:
            values = group[f"metric/{m}"].dropna()
            spread = values.std(ddof=1) if len(values) > 1 else 0.0
            cells.append("–" if values.empty else f"{values.mean():.3g} ± {spread:.2g}")
        body.append([task, display_label(key, names), str(len(group)), *cells])
    caption = "Training metrics at the final evaluation (mean of the last chunk of updates), mean ± std over seeds."
    return caption, ["task", "algorithm", "seeds", *metrics], body


def only_tasks(rows: pd.DataFrame, tasks: Sequence[str]) -> pd.DataFrame:
    """The rows of `tasks`; a task without rows is a HarnessError naming the tasks there are."""
    missing = sorted(set(tasks) - set(rows["task"]))
    if missing:
        raise HarnessError(
            f"no results for task(s) {', '.join(missing)}; the run dirs hold {', '.join(sorted(rows['task'].unique()))}"
        )
    return rows[rows["task"].isin(tasks)]


def _steps_label(step: int) -> str:
    return f"{step // 1000}k" if step % 1000 == 0 and step >= 1000 else str(step)


def goal_grids(rows: pd.DataFrame, algos: Sequence[str], names: Mapping[str, str] = DISPLAY_NAMES) -> list[Grid]:
    """One (caption, header, body) per task: each evaluation goal's success at the final evaluation,
    the mean over seeds and each seed's value (seed order), a line per column: which goals a method solves."""
    final = rows[rows["final"].astype(bool) & rows["algo"].isin(algos)]
    goals = {
        task: [c for c in sorted(of_task.columns) if c.startswith("task/") and of_task[c].notna().any()]
        for task, of_task in final.groupby("task")
    }
    bodies: dict[str, list[list[str]]] = {task: [] for task in sorted(goals)}
    for task, key, group in _columns_of_tasks(final, algos):
        seeds = group.sort_values("seed")
        cells = [f"{seeds[g].mean():.0f} ({' / '.join(f'{v:.0f}' for v in seeds[g])})" for g in goals[task]]
        bodies[task].append([display_label(key, names), str(len(seeds)), *cells])
    caption = "{}: success (%) on each evaluation goal at the final evaluation, mean over seeds (each seed's)."
    return [
        (caption.format(task), ["algorithm", "seeds", *(g.removeprefix("task/") for g in goals[task])], body)
        for task, body in bodies.items()
    ]


def cost_grid(rows: pd.DataFrame, algos: Sequence[str], names: Mapping[str, str] = DISPLAY_NAMES) -> Grid:
    """(caption, header, body): what a finished cell cost, from its final row's timings (harness/cell.py),
    mean over the cells of each (task, column): wall minutes, seconds in setup / training (compile included) /
    evaluation, and training updates/s."""
    final = rows[rows["final"].astype(bool) & rows["algo"].isin(algos)]
    body = []
    for task, key, group in _columns_of_tasks(final, algos):
        mean = group[["wall_time_s", "time/setup_s", "time/train_s", "time/eval_s", "step"]].mean()
        body.append(
            [
                task,
                display_label(key, names),
                str(len(group)),
                f"{int(mean['step']):,}",
                f"{mean['wall_time_s'] / 60:.1f}",
                *(f"{mean[c]:.0f}" for c in ("time/setup_s", "time/train_s", "time/eval_s")),
                f"{mean['step'] / mean['time/train_s']:.0f}",
            ]
        )
    caption = (
        "Cost per finished cell (mean over its cells): wall minutes from start to its last row, summed over resumes; "
        "seconds of setup, training (compile included) and evaluation; updates/s = updates / training seconds. "
        "Cells ran as the grid placed them: cells running at the same time share the machine, and these figures "
        "include that."
    )
    header = ["task", "algorithm", "cells", "updates", "wall min", "setup s", "train s", "eval s", "updates/s"]
    return caption, header, body


def _curve_cell(mean: pd.Series, std: pd.Series, count: pd.Series, step: int, full: int) -> str:
    """ "mean ± std" at one step, "(n=K)" when fewer than `full` seeds reached it; no std for one seed."""
    if step not in mean.index:
        return "–"
    spread = f" ± {std[step]:.1f}" if count[step] > 1 else ""
    return f"{mean[step]:.1f}{spread}" + (f" (n={count[step]})" if count[step] < full else "")


def curve_grids(rows: pd.DataFrame, algos: Sequence[str], names: Mapping[str, str] = DISPLAY_NAMES) -> list[Grid]:
    """One (caption, header, body) per task: the score at every evaluation step, mean ± std over the seeds
    that reached that step (n=K where fewer than the column's seeds did; no std for one seed), a line per column."""
    shown = rows[rows["algo"].isin(algos)]
    steps = {task: sorted(of_task["step"].unique()) for task, of_task in shown.groupby("task")}
    bodies: dict[str, list[list[str]]] = {task: [] for task in sorted(steps)}
    for task, key, group in _columns_of_tasks(shown, algos):
        by_step = group.groupby("step")["score"]
        mean, std, count = by_step.mean(), by_step.std(ddof=1), by_step.count()
        full = count.max()
        cells = [_curve_cell(mean, std, count, s, full) for s in steps[task]]
        bodies[task].append([display_label(key, names), str(full), *cells])
    return [
        (
            f"{task}: score at each evaluation (updates), mean ± std over seeds.",
            ["algorithm", "seeds", *map(_steps_label, steps[task])],
            body,
        )
        for task, body in bodies.items()
    ]


def _report_rows(dirs: Iterable[Path | str | RunSource], opts: ReportOptions) -> tuple[list[RunSource], pd.DataFrame]:
    """The run sources and their rows (of `opts.tasks` only), checked before anything is scored: the reference
    paper is known (before any result is read), there are rows, and they log `opts.metrics`."""
    if opts.reference not in (None, "paper"):
        reference_source(opts.preset, opts.reference)
    sources = [run_source(d) for d in dirs]
    rows = load_results(sources)
    if rows.empty:
        raise HarnessError(f"no results in {', '.join(map(str, sources))}: no evaluation row written yet")
    rows = rows if opts.tasks is None else only_tasks(rows, opts.tasks)
    check_metrics(rows, opts.metrics)
    return sources, rows


def _report_failures(sources: Sequence[RunSource], tasks: Sequence[str] | None) -> pd.DataFrame:
    """The sources' failed cells, of `tasks` only where given (a failed cell of another task is no row here)."""
    failures = load_failures(sources)
    return failures if tasks is None or failures.empty else failures[failures["task"].isin(tasks)]


def _selected_scores(scores: pd.DataFrame, algos: Sequence[str], preset: str) -> pd.DataFrame:
    """The scores of the table's algorithms; none is a HarnessError naming what the results hold."""
    selected = scores[scores["algo"].isin(algos)]
    if selected.empty:
        raise HarnessError(
            f"preset {preset!r} shows {', '.join(algos)} but the results hold "
            f"{', '.join(sorted(scores['algo'].unique()))}; choose another --preset"
        )
    return selected


def _summary(
    selected: pd.DataFrame, failures: pd.DataFrame, algos: Sequence[str], preset_name: str, opts: ReportOptions
) -> tuple[pd.DataFrame, str]:
    """The summary table and its caption, with the published columns of `opts.reference` where asked."""
    cols_axis = "algo" if opts.rows_axis == "task" else "task"
    table = summary_table(selected, opts.rows_axis, cols_axis, failures=failures, algos=algos)
    caption = report_caption(selected, opts.mode, int(table["n_expected"].max().max()))
    if opts.reference is None:
        return table, caption
    stand_in = stand_ins(selected)
    table = add_reference(table, preset_name, opts.reference, stand_in)
    return table, caption + " " + reference_caption(preset_name, table, opts.reference, stand_in)


def _extra_grids(rows: pd.DataFrame, algos: Sequence[str], opts: ReportOptions) -> list[Grid]:
    """The tables asked for beside the summary: training metrics, curves, goals, costs."""
    names = opts.names
    grids = [metrics_grid(rows, algos, opts.metrics, names)] if opts.metrics else []
    grids += curve_grids(rows, algos, names) if opts.curves else []
    grids += goal_grids(rows, algos, names) if opts.goals else []
    return grids + ([cost_grid(rows, algos, names)] if opts.costs else [])


def _document(
    table: pd.DataFrame,
    caption: str,
    grids: Sequence[Grid],
    written: Sequence[Path],
    sources: Sequence[RunSource],
    opts: ReportOptions,
) -> str:
    """The Markdown or LaTeX report: the summary table, the other tables, the figures written, provenance lines."""
    parts = [render_table(table, caption, opts.fmt, opts.names), *(render_grid(g, opts.fmt) for g in grids)]
    parts += [comment("Plots: " + ", ".join(map(str, written)), opts.fmt) + "\n"] if written else []
    parts += [comment(line, opts.fmt) + "\n" for line in provenance(sources)]
    return "\n".join(parts)


def render_report(dirs: Iterable[Path | str | RunSource], options: ReportOptions | None = None) -> str:
    """The report of run dirs (`harness.results.run_source`: DIR or DIR:ALGO,ALGO) as `options` say
    (default: `ReportOptions()`): the table of the preset's columns (`_table_algos`), with published columns
    for `options.reference`, and for markdown/latex the rliable statistics and the extra tables asked for;
    figures to `options.plots_dir` when given; provenance lines last. Raises HarnessError for no results, an
    unknown preset, reference, task or algorithm."""
    opts = options or ReportOptions()
    sources, rows = _report_rows(dirs, opts)
    scores, failures = final_scores(rows, opts.mode), _report_failures(sources, opts.tasks)
    preset_name, chosen, algos = _table_algos(opts.preset, scores, opts.algos, opts.tasks)
    selected, shown = _selected_scores(scores, algos, opts.preset), rows[rows["algo"].isin(algos)]
    if not opts.allow_mixed_data:
        check_same_data(shown, data_by_cell(sources))
    table, caption = _summary(selected, failures, algos, preset_name, opts)
    clean = drop_failed(selected, failures)
    if opts.fmt == "csv":  # the table only: no statistics, no other tables
        _plots(opts, chosen, shown, table, None, clean, algos)
        return to_csv(table)
    keys = measured_keys(task_rows(table)["mean"].columns)
    grids, intervals = stats_grids(clean, keys, chosen.comparison, opts.names, opts.reps) if opts.stats else ([], None)
    grids += _extra_grids(rows, algos, opts)
    written = _plots(opts, chosen, shown, table, intervals, clean, algos)
    return _document(table, caption, grids, written, sources, opts)


def _plots(
    opts: ReportOptions,
    chosen: Preset,
    shown: pd.DataFrame,
    table: pd.DataFrame,
    intervals: pd.DataFrame | None,
    clean: pd.DataFrame,
    algos: Sequence[str],
) -> list[Path]:
    """The report's figures in `opts.plots_dir` (none without one): learning curves (of the score and each of
    `opts.metrics`), per-task bars, the aggregate intervals, and for a sweep preset score vs each swept value."""
    if opts.plots_dir is None:
        return []
    plots_dir, names = opts.plots_dir, opts.names
    written = plot_learning_curves(shown, plots_dir, names)
    for m in opts.metrics:
        written += plot_learning_curves(
            shown.dropna(subset=[f"metric/{m}"]), plots_dir, names, value=f"metric/{m}", filename=f"curve_{m}"
        )
    written += plot_per_task_bars(table, plots_dir, names)
    written += plot_aggregate(intervals, plots_dir, names) if intervals is not None else []
    if chosen.algos is None:
        overrides = [parse_overrides(o) for o in clean["overrides"]]
        swept = sorted({k for items in overrides for k, v in items.items() if as_number(v) is not None})
        written += [p for k in swept for p in plot_sweep(clean, algos[:1], k, plots_dir, names)]
    return written
