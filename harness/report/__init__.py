"""Tables, statistics and plots of one or more run directories, in the format of a paper's tables.

Pipeline (each step is a small pure function; `render_report` ties them together for the CLI, as a
`ReportOptions` says):

    rows   = load_results(dirs)                  one row per (cell, evaluation step)
    scores = final_scores(rows, mode)            one score per (task, algo, overrides, seed)
    table  = summary_table(scores, failures=...) mean, std, n per (task, column); incomplete cells counted
    table  = add_reference(table, preset)        optional: its paper's numbers as "X (published)" columns
    to_markdown / to_latex / to_csv              bold = the paper's rule (`bold_mask`), † = incomplete cell

Conventions, stated once:
- std is the sample standard deviation (ddof=1) over seeds; a cell with one seed has no std (shown without
  "±"). The paper does not say which it uses.
- A column is an algorithm, or "algo[overrides]" when the cell has config overrides (so sweeps work).
- The columns: a preset's algorithms in its order, then every other algorithm the run dirs hold, by name
  (a sweep preset: one algorithm's overrides); `ReportOptions.algos` (`--algos`) chooses and orders them.
- Seeds of a failed cell (failed/<cell>.json, and no final row in any run dir) are left out of the mean;
  a cell with failed, missing or unfinished seeds carries a † footnote such as "n=3/5 seeds, 2 failed".
  Unfinished = no final evaluation yet: its latest evaluation (mode "final") is used and counted in the table;
  the statistics (aggregates, probability of improvement, paired tests) use finished cells only.
- A cell comes from one run dir: `load_results` refuses a cell found in two (it would be scored best-of-two
  or pooled); `DIR:ALGO,ALGO` takes only some algorithms' cells from a dir.
- The cells of one (task, column) were trained on the same data: cells whose manifests record different
  dataset hashes are refused unless `allow_mixed_data` (cells recorded without one are unknown, not refused).

Modules: `columns` (column keys and shown names), `scores` (scores, summary table, bolding), `reference`
(published columns), `render` (Markdown, LaTeX, CSV), `stats` (rliable intervals, probability of improvement,
paired test), `plots`, `provenance`, `assemble` (`ReportOptions`, `render_report`), `pair` (`harness report
--pair`: a paired decision's document, `pair_report`) and `power` (the seed pairs a difference needs). The
report's API is importable from here; the helpers the modules share are public names of the module they belong to
(e.g. `columns.ordered_keys`, `scores.task_rows`, `render.render_grid`).
"""

from harness.report.assemble import ReportOptions, check_metrics, metrics_grid, render_report
from harness.report.columns import (
    AXES,
    CELL,
    DISPLAY_NAMES,
    FORMATS,
    MODES,
    PUBLISHED,
    STATS,
    column_key,
    display_label,
    parse_overrides,
)
from harness.report.plots import plot_aggregate, plot_learning_curves, plot_per_task_bars, plot_sweep
from harness.report.provenance import check_same_data, data_by_cell, provenance
from harness.report.reference import add_reference, reference_caption, stand_ins
from harness.report.render import Grid, report_caption, to_csv, to_latex, to_markdown
from harness.report.scores import BOLD_FRACTION, bold_mask, drop_failed, failed_seeds, final_scores, summary_table
from harness.report.stats import (
    POOLED,
    aggregate_intervals,
    paired_comparison,
    probability_of_improvement,
    score_matrices,
)

__all__ = [
    "AXES",
    "BOLD_FRACTION",
    "CELL",
    "DISPLAY_NAMES",
    "FORMATS",
    "MODES",
    "PUBLISHED",
    "ReportOptions",
    "STATS",
    "Grid",
    "add_reference",
    "aggregate_intervals",
    "bold_mask",
    "check_metrics",
    "check_same_data",
    "column_key",
    "data_by_cell",
    "display_label",
    "drop_failed",
    "failed_seeds",
    "final_scores",
    "metrics_grid",
    "POOLED",
    "paired_comparison",
    "parse_overrides",
    "plot_aggregate",
    "plot_learning_curves",
    "plot_per_task_bars",
    "plot_sweep",
    "probability_of_improvement",
    "provenance",
    "reference_caption",
    "render_report",
    "report_caption",
    "score_matrices",
    "stand_ins",
    "summary_table",
    "to_csv",
    "to_latex",
    "to_markdown",
]
