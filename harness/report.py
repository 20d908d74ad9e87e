"""Tables, statistics and plots of one or more run directories, in the RD-HRL paper's format.

Pipeline (each step is a small pure function; `render_report` ties them together for the CLI):

    rows   = load_results(dirs)                  one row per (cell, evaluation step)
    scores = final_scores(rows, mode)            one score per (task, algo, overrides, seed)
    table  = summary_table(scores, failures=...) mean, std, n per (task, column); incomplete cells counted
    table  = add_reference(table, preset)        optional: the paper's numbers as "X (published)" columns
    to_markdown / to_latex / to_csv              bold = the paper's rule (`bold_mask`), † = incomplete cell

Conventions, stated once:
- std is the sample standard deviation (ddof=1) over seeds; a cell with one seed has no std (shown without
  "±"). The paper does not say which it uses.
- A column is an algorithm, or "algo[overrides]" when the cell has config overrides (so sweeps work).
- Seeds of a failed cell (failed/<cell>.json, and no final row in any run dir) are left out of the mean;
  a cell with failed, missing or unfinished seeds carries a † footnote such as "n=3/5 seeds, 2 failed".
  Unfinished = no final evaluation yet: its latest evaluation (mode "final") is used and counted.
- A cell present in several run dirs counts once (its final row, else its latest row).
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import scipy.stats
from matplotlib.figure import Figure
from rliable import library as rly
from rliable import metrics

from harness.errors import HarnessError
from harness.results import load_failures, load_results

MODES = ("final", "best")
FORMATS = ("markdown", "latex", "csv")
AXES = ("task", "algo")
STATS = ("mean", "std", "n", "n_expected", "n_failed", "n_unfinished")
CELL = ["task", "algo", "overrides", "seed"]
BOLD_FRACTION = 0.97
PUBLISHED = " (published)"

# Column sets mirroring the paper's tables (algorithms of our registry); "sweep" = one algo's overrides.
PRESETS: dict[str, list[str] | None] = {
    "main": ["gcbc", "gciql", "hgcbc", "hiql", "rdhrl"],
    "ablation": ["hiql", "rdhrl-tre", "rdhrl-hp", "rdhrl-te", "rdhrl-cu", "rdhrl"],
    "hgcbc": ["hgcbc", "rdhgcbc"],
    "diagnosis": ["hiql", "rdhrl-paper", "rdhrl"],  # RD-HRL's decision-level target choices (not a paper table)
    "sweep": None,
}
# Our algorithm names -> the paper's (also the column names of harness/reference/rdhrl_paper.json).
DISPLAY_NAMES: dict[str, str] = {
    "gcbc": "GCBC",
    "gciql": "GC-IQL",
    "hiql": "HIQL",
    "hgcbc": "HGCBC",
    "rdhrl": "RD-HRL",
    "rdhrl-paper": "RD-HRL (literal)",
    "rdhrl-tre": "RD-HRL-TRE",
    "rdhrl-hp": "RD-HRL-HP",
    "rdhrl-te": "RD-HRL-TE",
    "rdhrl-cu": "RD-HRL-CU",
    "rdhrl-ti": "RD-HRL-TI",
    "rdhgcbc": "RD-HGCBC",
}
# Paper tables each preset takes published numbers from, first match per (column, task) wins.
PAPER_TABLES: dict[str, tuple[str, ...]] = {
    "main": ("table1", "table6", "table10"),
    "ablation": ("table2", "table1"),
    "hgcbc": ("table10",),
    "diagnosis": (),
    "sweep": ("table8",),
}
# (algo, override key) -> the paper's name of that parameter in its sweep table (Table 8: "N = 60").
SWEEP_PARAMETERS: dict[tuple[str, str], str] = {("rdhrl", "n_clusters"): "N"}
# (x, y) of the probability-of-improvement and paired comparisons each preset reports.
COMPARISONS: dict[str, tuple[str, str]] = {
    "main": ("rdhrl", "hiql"),
    "ablation": ("rdhrl", "hiql"),
    "hgcbc": ("rdhgcbc", "hgcbc"),
    "diagnosis": ("rdhrl", "hiql"),
}
REFERENCE_PATH = Path(__file__).parent / "reference" / "rdhrl_paper.json"


def _check(value: str, valid: Sequence[str], what: str) -> None:
    if value not in valid:
        raise HarnessError(f"unknown {what} {value!r}; valid choices: {', '.join(valid)}")


# ---------------------------------------------------------------------------------------------- columns


def column_key(algo: str, overrides: str) -> str:
    """A table column: the algorithm, or "algo[overrides]" when the cell has config overrides."""
    return f"{algo}[{overrides}]" if overrides else algo


def _split_key(key: str) -> tuple[str, str]:
    algo, _, rest = key.partition("[")
    return algo, rest[:-1]


def display_label(key: str, names: Mapping[str, str] = DISPLAY_NAMES) -> str:
    """The shown name of a column key: rdhrl[n_clusters=60] -> RD-HRL[n_clusters=60], hiql (published) ->
    HIQL (published); algorithms missing from `names` keep their name."""
    base = key.removesuffix(PUBLISHED)
    algo, overrides = _split_key(base)
    return column_key(names.get(algo, algo), overrides) + key[len(base) :]


def parse_overrides(overrides: str) -> dict[str, str]:
    """An overrides string as a dict: n_clusters=60,waysteps=25 -> {"n_clusters": "60", "waysteps": "25"}."""
    items = re.split(r",(?=[^,=]+=)", overrides) if overrides else []
    return dict(item.split("=", 1) for item in items)


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _overrides_order(overrides: str) -> tuple[tuple[int, float, str], ...]:
    """Sort key: no overrides first, then by each value, numerically where it is a number."""
    values = parse_overrides(overrides).values()
    return tuple((0, num, "") if (num := _number(v)) is not None else (1, 0.0, v) for v in values)


def _with_keys(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.assign(key=[column_key(a, o) for a, o in zip(frame["algo"], frame["overrides"])])


def _ordered_keys(frame: pd.DataFrame, algos: Sequence[str] | None) -> list[str]:
    rank = {a: i for i, a in enumerate(algos or ())}
    pairs = frame[["algo", "overrides"]].drop_duplicates().itertuples(index=False)
    ordered = sorted(
        pairs, key=lambda p: (rank.get(p.algo, len(rank)), p.algo, _overrides_order(p.overrides))
    )
    return [column_key(p.algo, p.overrides) for p in ordered]


def _measured(keys: Iterable[str]) -> list[str]:
    return [k for k in keys if not k.endswith(PUBLISHED)]


# ----------------------------------------------------------------------------------------------- scores


def final_scores(rows: pd.DataFrame, mode: str = "final") -> pd.DataFrame:
    """One score per cell (task, algo, overrides, seed) from `load_results` rows.

    mode "final": the row with final == True (a cell without one: its largest step); "best": the maximum
    over the cell's evaluations (the earliest step reaching it). `finished` says whether the cell has a
    final row. Columns: task, algo, overrides, seed, score, step, finished, suite, profile, run_dir.
    """
    _check(mode, MODES, "mode")
    rows = rows.assign(final=rows["final"].astype(bool))
    rows = rows.assign(finished=rows.groupby(CELL)["final"].transform("any").astype(bool))
    by, ascending = (
        (["final", "step"], [True, True]) if mode == "final" else (["score", "step"], [True, False])
    )
    picked = rows.sort_values(by, ascending=ascending, kind="stable").groupby(CELL).tail(1)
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


# ------------------------------------------------------------------------------------------------ table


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
        raise HarnessError(
            f"rows and columns must be 'task' and 'algo' (one each), not {rows_axis!r}/{cols_axis!r}"
        )
    failed = failed_seeds(scores, failures)
    used = _anti_join(scores, failed)
    if algos is not None:
        used, failed = used[used["algo"].isin(algos)], failed[failed["algo"].isin(algos)]
    used, failed = _with_keys(used), _with_keys(failed)
    keys = _ordered_keys(pd.concat([used, failed]), algos)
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
    wide = cells.unstack("algo").reindex(
        columns=pd.MultiIndex.from_product([STATS, keys], names=["stat", "algo"])
    )
    wide.index.name = "task"
    return _transpose(wide) if rows_axis == "algo" else wide


def _transpose(table: pd.DataFrame) -> pd.DataFrame:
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


def _task_rows(table: pd.DataFrame) -> pd.DataFrame:
    return table if table.index.name == "task" else _transpose(table)


def _bold_cells(table: pd.DataFrame) -> pd.DataFrame:
    """`bold_mask` per task over the measured columns of a summary table (published ones never bold)."""
    means = _task_rows(table)["mean"].astype(float)
    mask = bold_mask(means[_measured(means.columns)]).reindex(columns=means.columns, fill_value=False)
    return mask if table.index.name == "task" else mask.T


# ------------------------------------------------------------------------------------------- reference


@cache
def load_reference() -> dict[str, Any]:
    """The paper's published numbers (harness/reference/rdhrl_paper.json)."""
    return json.loads(REFERENCE_PATH.read_text())


def _paper_task(task: str, paper_tasks: Iterable[str]) -> str | None:
    """Our task name -> the paper's, ignoring case, a version suffix and a D4RL prefix:
    "antmaze-large-play-v2" and "D4RL/antmaze/large-play-v1" -> "antmaze-large-play"; None if not reported."""
    name = re.sub(r"-v\d+$", "", task.lower().replace("/", "-")).removeprefix("d4rl-")
    return {t.lower(): t for t in paper_tasks}.get(name)


def _paper_column(key: str) -> str | None:
    """The paper's column for one of ours: "RD-HRL" for rdhrl, "N = 60" for rdhrl[n_clusters=60]."""
    algo, overrides = _split_key(key)
    if not overrides:
        return DISPLAY_NAMES.get(algo)
    items = parse_overrides(overrides)
    if len(items) != 1:
        return None
    ((name, value),) = items.items()
    parameter, number = SWEEP_PARAMETERS.get((algo, name)), _number(value)
    return None if parameter is None or number is None else f"{parameter} = {number:g}"


def _published(key: str, preset: str, tasks: Iterable[str]) -> dict[str, dict[str, float | None]]:
    column, found = _paper_column(key), {}
    for table in PAPER_TABLES[preset]:
        scores = load_reference()["tables"][table]["scores"].get(column, {})
        for task in tasks:
            entry = scores.get(_paper_task(task, scores) or "")
            if entry is not None and task not in found:
                found[task] = entry
    return found


def add_reference(table: pd.DataFrame, preset: str) -> pd.DataFrame:
    """Append the paper's numbers as "X (published)" columns, for the measured columns the paper reports.

    Numbers come from the preset's tables (PAPER_TABLES), first match per task; tasks the paper does not
    report stay NaN, and a column the paper never reports for these tasks is not added. Published cells
    have n = n_expected = NaN (never marked) and are not part of bolding.
    """
    _check(preset, tuple(PAPER_TABLES), "preset")
    if table.index.name == "algo":
        return _transpose(add_reference(_transpose(table), preset))
    added: dict[tuple[str, str], pd.Series] = {}
    for key in _measured(table["mean"].columns):
        found = _published(key, preset, table.index)
        if not found:
            continue
        cells = {stat: pd.Series(np.nan, index=table.index) for stat in STATS}
        cells["n_failed"] = cells["n_unfinished"] = pd.Series(0, index=table.index)
        for task, entry in found.items():
            cells["mean"][task] = entry["mean"]
            cells["std"][task] = np.nan if entry["std"] is None else entry["std"]
        added.update({(stat, key + PUBLISHED): series for stat, series in cells.items()})
    if not added:
        return table
    keys = [*table["mean"].columns, *dict.fromkeys(k for _, k in added)]
    out = pd.concat([table, pd.DataFrame(added, index=table.index)], axis=1)
    return out.reindex(columns=pd.MultiIndex.from_product([STATS, keys], names=table.columns.names))


def reference_caption(preset: str, table: pd.DataFrame) -> str:
    """The caption sentence for the published columns `add_reference` added (or did not)."""
    if not any(k.endswith(PUBLISHED) for k in _task_rows(table)["mean"].columns):
        return (
            "The RD-HRL paper reports none of these tasks for these columns, so no published column is shown."
        )
    tables = ", ".join(t.replace("table", "Table ") for t in PAPER_TABLES[preset])
    return (
        f"Published columns: RD-HRL paper ({tables}), mean ± std as printed; they are not bolded and do not "
        "count in the task's maximum."
    )


# ---------------------------------------------------------------------------------------------- render


def _latex_escape(text: str) -> str:
    return text.translate(
        str.maketrans(
            {
                "\\": r"\textbackslash{}",
                "&": r"\&",
                "%": r"\%",
                "$": r"\$",
                "#": r"\#",
                "_": r"\_",
                "{": r"\{",
                "}": r"\}",
                "~": r"\textasciitilde{}",
                "^": r"\textasciicircum{}",
                "±": r"$\pm$",
                "≥": r"$\geq$",
                "×": r"$\times$",
                "†": r"$\dagger$",
                "−": r"$-$",
                "–": "--",
            }
        )
    )


def _markdown_cell(mean: str, std: str | None, bold: bool) -> str:
    text = mean if std is None else f"{mean} ± {std}"
    return f"**{text}**" if bold else text


def _latex_cell(mean: str, std: str | None, bold: bool) -> str:
    text = mean if std is None else f"{mean} \\pm {std}"
    return f"$\\mathbf{{{text}}}$" if bold else f"${text}$"


@dataclass(frozen=True)
class _Style:
    escape: Callable[[str], str]
    cell: Callable[[str, str | None, bool], str]  # formatted mean, formatted std or None, bold -> cell
    mark: Callable[[int], str]  # footnote marker k
    missing: str
    comment: Callable[[str], str]


_MARKDOWN = _Style(
    escape=lambda s: s.replace("|", r"\|"),
    cell=_markdown_cell,
    mark=lambda k: f"†{k}",
    missing="–",
    comment=lambda s: s,
)
_LATEX = _Style(
    escape=_latex_escape,
    cell=_latex_cell,
    mark=lambda k: f"\\textsuperscript{{\\dag{k}}}",
    missing="--",
    comment=lambda s: f"% {s}",
)


def _note(n: int, expected: float, failed: int, unfinished: int) -> str | None:
    """The footnote of an incomplete measured cell ("n=3/5 seeds, 2 failed"); None if complete."""
    if pd.isna(expected):
        return None
    missing = int(expected) - n - failed
    parts = [f"{failed} failed"] * bool(failed) + [f"{missing} not run"] * (missing > 0)
    parts += [f"{unfinished} unfinished"] * bool(unfinished)
    return f"n={n}/{int(expected)} seeds, " + ", ".join(parts) if parts else None


def _axis_label(axis: str, value: str, names: Mapping[str, str]) -> str:
    return display_label(value, names) if axis == "algo" else value


def _table_cells(
    table: pd.DataFrame, style: _Style, names: Mapping[str, str], decimals: int
) -> tuple[list[str], list[list[str]], list[str]]:
    """Header, body and footnotes of a summary table as `style` text."""
    bold, notes = _bold_cells(table), {}
    row_axis, col_axis = table.index.name, table.columns.names[1]
    cols = list(table["mean"].columns)
    header = [row_axis, *(style.escape(_axis_label(col_axis, c, names)) for c in cols)]
    body = []
    for row in table.index:
        line = [style.escape(_axis_label(row_axis, row, names))]
        for col in cols:
            cell = table.xs(col, axis=1, level=1).loc[row]
            mean, std = cell["mean"], cell["std"]
            text = (
                style.missing
                if pd.isna(mean)
                else style.cell(
                    f"{mean:.{decimals}f}",
                    None if pd.isna(std) else f"{std:.{decimals}f}",
                    bool(bold.loc[row, col]),
                )
            )
            note = _note(
                0 if pd.isna(cell["n"]) else int(cell["n"]),
                cell["n_expected"],
                int(cell["n_failed"]),
                int(cell["n_unfinished"]),
            )
            line.append(
                text if note is None else f"{text} {style.mark(notes.setdefault(note, len(notes) + 1))}"
            )
        body.append(line)
    return header, body, [f"{style.mark(k)}: {note}" for note, k in notes.items()]


def _markdown_grid(header: list[str], body: list[list[str]], caption: str, footnotes: list[str]) -> str:
    lines = [
        caption,
        "",
        "| " + " | ".join(header) + " |",
        "| " + " | ".join(["---"] + ["---:"] * (len(header) - 1)) + " |",
    ]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    lines += ["", "; ".join(footnotes)] if footnotes else []
    return "\n".join(lines) + "\n"


def _latex_grid(header: list[str], body: list[list[str]], caption: str, footnotes: list[str]) -> str:
    lines = [
        "\\begin{table}",
        "\\centering",
        f"\\caption{{{caption}}}",
        f"\\begin{{tabular}}{{l{'c' * (len(header) - 1)}}}",
        "\\toprule",
        " & ".join(header) + " \\\\",
        "\\midrule",
        *(" & ".join(row) + " \\\\" for row in body),
        "\\bottomrule",
        "\\end{tabular}",
    ]
    lines += ["\\par\\smallskip", "{\\footnotesize " + "; ".join(footnotes) + "\\par}"] if footnotes else []
    return "\n".join([*lines, "\\end{table}"]) + "\n"


def to_markdown(
    table: pd.DataFrame, caption: str, names: Mapping[str, str] = DISPLAY_NAMES, decimals: int = 1
) -> str:
    """GitHub-flavoured Markdown: the caption line, the table ("86.8 ± 4.6", bold **...**), † footnotes."""
    header, body, footnotes = _table_cells(table, _MARKDOWN, names, decimals)
    return _markdown_grid(header, body, caption, footnotes)


def to_latex(
    table: pd.DataFrame, caption: str, names: Mapping[str, str] = DISPLAY_NAMES, decimals: int = 1
) -> str:
    """A booktabs table environment: cells "$86.8 \\pm 4.6$", bold "$\\mathbf{...}$", names escaped."""
    header, body, footnotes = _table_cells(table, _LATEX, names, decimals)
    return _latex_grid(header, body, _latex_escape(caption), footnotes)


def to_csv(table: pd.DataFrame) -> str:
    """One line per (row, column) cell with every stat and its bold flag (unrounded; raw names)."""
    cells = table.stack(level=1, future_stack=True).astype({"n": "Int64", "n_expected": "Int64"})
    cells["bold"] = _bold_cells(table).stack(future_stack=True)
    return cells.reset_index().to_csv(index=False)


def report_caption(scores: pd.DataFrame, mode: str, n_seeds: int) -> str:
    """What the table shows: score definition, statistics, bolding, profiles and run dirs."""
    what = "final evaluation of each run" if mode == "final" else "best evaluation of each run over training"
    profiles = sorted(scores["profile"].unique())
    mixed = " (mixed: the table combines profiles)" if len(profiles) > 1 else ""
    return (
        f"Score = {what}; mean ± std (sample std, ddof=1) over {n_seeds} seeds; bold: ≥ 0.97 × the task's "
        "best measured mean; † marks cells with failed, missing or unfinished seeds (see notes). "
        f"Profile: {', '.join(profiles)}{mixed}. Run dirs: {', '.join(sorted(scores['run_dir'].unique()))}."
    )


# ------------------------------------------------------------------------------------------- statistics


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
    keyed = _with_keys(scores)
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


def aggregate_intervals(
    scores: pd.DataFrame, algos: Sequence[str], reps: int = 2000, seed: int = 0
) -> pd.DataFrame:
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
    algo_x: str = "rdhrl",
    baselines: Sequence[str] | None = None,
    reps: int = 2000,
    seed: int = 0,
) -> pd.DataFrame:
    """rliable's P(X > Y): per task the probability that a run of X beats a run of Y (ties count 0.5),
    averaged over the tasks all compared columns have; 95% stratified-bootstrap CIs. One line per baseline.
    Default baselines: every other column of `scores`."""
    if baselines is None:
        baselines = [k for k in _ordered_keys(scores, None) if k != algo_x]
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


def paired_comparison(scores: pd.DataFrame, a: str = "rdhrl", b: str = "hiql") -> pd.DataFrame:
    """Per task, the mean difference a - b over seeds both have (paired by seed id), with the 95% CI and
    p-value of a paired t-test (scipy.stats.ttest_rel). Fewer than 2 pairs: CI and p are NaN; identical
    differences: the CI is that difference and p is NaN."""
    keyed = _with_keys(scores).set_index(["task", "seed"])
    pairs = pd.concat(
        {"a": keyed.loc[keyed["key"] == a, "score"], "b": keyed.loc[keyed["key"] == b, "score"]},
        axis=1,
        join="inner",
    )
    if pairs.empty:
        raise HarnessError(f"no (task, seed) has scores for both {a!r} and {b!r}")
    lines = []
    for task, pair in pairs.groupby(level="task"):
        diff = pair["a"] - pair["b"]
        low = high = p = np.nan
        if len(pair) > 1 and diff.nunique() == 1:  # no spread: the CI is the point, the test is undefined
            low = high = diff.iloc[0]
        elif len(pair) > 1:
            test = scipy.stats.ttest_rel(pair["a"], pair["b"])
            (low, high), p = test.confidence_interval(0.95), test.pvalue
        lines.append(
            {
                "task": task,
                "a": a,
                "b": b,
                "pairs": len(pair),
                "mean_diff": diff.mean(),
                "ci_low": low,
                "ci_high": high,
                "p_value": p,
            }
        )
    return pd.DataFrame(lines)


def _interval(estimate: float, low: float, high: float, decimals: int) -> str:
    """Estimate and CI as "85.3 [80.1, 90.2]"; just the estimate without an interval (one pair)."""
    if np.isnan(low):
        return f"{estimate:.{decimals}f}"
    return f"{estimate:.{decimals}f} [{low:.{decimals}f}, {high:.{decimals}f}]"


Grid = tuple[str, list[str], list[list[str]]]  # caption, header, body of a plain statistics table


def _aggregate_grid(intervals: pd.DataFrame, names: Mapping[str, str], reps: int) -> Grid:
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


def _stats_grids(
    clean: pd.DataFrame,
    keys: list[str],
    comparison: tuple[str, str] | None,
    names: Mapping[str, str],
    reps: int,
) -> tuple[list[Grid], pd.DataFrame | None]:
    """The statistics tables of a report (none if no task has every column), and the aggregate intervals.

    Aggregate IQM/mean for every column; with the preset's (x, y) comparison present, P(x > each other
    column) and the paired x - y differences too."""
    if not _common_tasks(_with_keys(clean), keys):
        return [], None
    intervals = aggregate_intervals(clean, keys, reps=reps)
    grids = [_aggregate_grid(intervals, names, reps)]
    if comparison is not None and set(comparison) <= set(keys):
        x, y = comparison
        poi = probability_of_improvement(clean, x, [k for k in keys if k != x], reps=reps)
        grids += [_improvement_grid(poi, names), _paired_grid(paired_comparison(clean, x, y), names)]
    return grids, intervals


# ------------------------------------------------------------------------------------------------ plots


def _save(fig: Figure, out_dir: Path | str, name: str) -> list[Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.{ext}" for ext in ("png", "pdf")]
    for path in paths:
        fig.savefig(path, bbox_inches="tight")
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
    rows: pd.DataFrame, out_dir: Path | str, names: Mapping[str, str] = DISPLAY_NAMES, value: str = "score",
    filename: str = "learning_curves",
) -> list[Path]:
    """`value` (the score, or a logged training metric "metric/NAME") vs training step, one panel per task,
    one line per column: mean over seeds and a t-based 95% CI band (none where a step has one seed), from
    every row (a failed seed's evaluations until it failed included); a score band is clipped to
    [0, 100]. Writes FILENAME.png and .pdf."""
    keyed = _with_keys(rows)
    tasks = sorted(keyed["task"].unique())
    colors = {k: f"C{i % 10}" for i, k in enumerate(_ordered_keys(keyed, None))}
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
    table = _task_rows(table)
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
    scores: pd.DataFrame, algo: str, key: str, out_dir: Path | str, names: Mapping[str, str] = DISPLAY_NAMES
) -> list[Path]:
    """Score vs the value of override `key` (e.g. n_clusters, waysteps) of `algo`'s runs: one line per
    task, mean ± std over seeds. Writes sweep_<algo>_<key>.png and .pdf."""
    mine = scores[scores["algo"] == algo]
    values = [_number(parse_overrides(o).get(key, "")) for o in mine["overrides"]]
    mine = mine.assign(value=values).dropna(subset=["value"])
    if mine.empty:
        raise HarnessError(f"no {algo} result has a numeric value for override {key!r}")
    fig = Figure(figsize=(5.0, 3.5))
    ax = fig.subplots()
    for task, sub in mine.groupby("task"):
        stats = sub.groupby("value")["score"].agg(["mean", "std"])
        ax.errorbar(
            stats.index, stats["mean"], yerr=stats["std"].fillna(0.0), marker="o", capsize=3, label=task
        )
    ax.set(xlabel=key, ylabel="score", title=names.get(algo, algo))
    ax.legend(fontsize="small")
    return _save(fig, out_dir, f"sweep_{algo}_{key}")


# ----------------------------------------------------------------------------------------------- report


def _preset_algos(preset: str, scores: pd.DataFrame) -> tuple[str, list[str]]:
    """(preset name, its algorithms); "sweep" picks the one algorithm run with several overrides,
    "sweep:ALGO" names it."""
    name, _, algo = preset.partition(":")
    _check(name, tuple(PRESETS), "preset")
    listed = PRESETS[name]
    if listed is not None:
        if algo:
            raise HarnessError(f"only the sweep preset takes an algorithm (sweep:ALGO), not {preset!r}")
        return name, listed
    if algo:
        return name, [algo]
    counts = scores.groupby("algo")["overrides"].nunique()
    swept = sorted(counts[counts > 1].index)
    if len(swept) != 1:
        raise HarnessError(
            f"preset sweep needs exactly one algorithm run with several overrides, found "
            f"{', '.join(swept) or 'none'}; name it with --preset sweep:ALGO"
        )
    return name, swept


def check_metrics(rows: pd.DataFrame, metrics: Sequence[str]) -> None:
    missing = [m for m in metrics if f"metric/{m}" not in rows.columns]
    if missing:
        known = sorted(c.removeprefix("metric/") for c in rows.columns if c.startswith("metric/"))
        raise HarnessError(f"no training metric {', '.join(missing)} in these rows; logged: {', '.join(known)}")


def metrics_grid(rows: pd.DataFrame, algos: Sequence[str], metrics: Sequence[str],
                 names: Mapping[str, str] = DISPLAY_NAMES) -> tuple[str, list[str], list[list[str]]]:
    """(caption, header, body) of the training metrics logged with each cell's final evaluation
    (the mean over the last chunk of updates): mean ± std over seeds per (task, column)."""
    check_metrics(rows, metrics)
    final = rows[rows["final"].astype(bool) & rows["algo"].isin(algos)]
    body = []
    for (task, algo, overrides), group in final.groupby(["task", "algo", "overrides"], sort=True):
        if group[[f"metric/{m}" for m in metrics]].isna().all().all():
            continue  # an algorithm that does not log these metrics
        cells = []
        for m in metrics:
            values = group[f"metric/{m}"].dropna()
            spread = values.std(ddof=1) if len(values) > 1 else 0.0
            cells.append("–" if values.empty else f"{values.mean():.3g} ± {spread:.2g}")
        body.append([task, display_label(column_key(algo, overrides), names), str(len(group)), *cells])
    caption = ("Training metrics at the final evaluation (mean of the last chunk of updates), mean ± std over "
               "seeds.")
    return caption, ["task", "algorithm", "seeds", *metrics], body


def render_report(
    dirs: Iterable[Path | str],
    fmt: str = "markdown",
    preset: str = "main",
    mode: str = "final",
    rows_axis: str = "task",
    reference: str | None = None,
    plots_dir: Path | str | None = None,
    stats: bool = True,
    names: Mapping[str, str] = DISPLAY_NAMES,
    columns: Sequence[str] | None = None,
    reps: int = 2000,
    metrics: Sequence[str] = (),
) -> str:
    """The report of run dirs: the preset's table (+ published columns with reference="paper"), and for
    markdown/latex the rliable statistics (stats=True); plots to `plots_dir` (PNG and PDF) when given.

    preset: main, ablation, hgcbc, or sweep / sweep:ALGO (the columns are one algorithm's overrides);
    `columns` replaces the preset's algorithms and their order; `names` maps algorithms to shown names;
    `metrics` adds a table of those training metrics (e.g. RD-HRL's ti_error) at the final evaluation.
    csv returns the table only. Raises HarnessError for no results, an unknown preset, format or mode."""
    _check(fmt, FORMATS, "format")
    _check(mode, MODES, "mode")
    _check(rows_axis, AXES, "rows axis")
    if reference not in (None, "paper"):
        raise HarnessError(f"unknown reference {reference!r}; valid choices: paper")
    dirs = [Path(d) for d in dirs]
    rows = load_results(dirs)
    if rows.empty:
        raise HarnessError(f"no results in {', '.join(map(str, dirs))}: no evaluation row written yet")
    check_metrics(rows, metrics)
    failures, scores = load_failures(dirs), final_scores(rows, mode)
    preset_name, algos = _preset_algos(preset, scores)
    algos = list(columns) if columns is not None else algos
    selected = scores[scores["algo"].isin(algos)]
    if selected.empty:
        raise HarnessError(
            f"preset {preset!r} shows {', '.join(algos)} but the results hold "
            f"{', '.join(sorted(scores['algo'].unique()))}; choose another --preset"
        )
    cols_axis = "algo" if rows_axis == "task" else "task"
    table = summary_table(selected, rows_axis, cols_axis, failures=failures, algos=algos)
    caption = report_caption(selected, mode, int(table["n_expected"].max().max()))
    if reference == "paper":
        table = add_reference(table, preset_name)
        caption += " " + reference_caption(preset_name, table)
    keys = _measured(_task_rows(table)["mean"].columns)
    clean = drop_failed(selected, failures)
    want_stats = stats and fmt != "csv"
    grids, intervals = (
        _stats_grids(clean, keys, COMPARISONS.get(preset_name), names, reps) if want_stats else ([], None)
    )
    if metrics and fmt != "csv":
        grids = [*grids, metrics_grid(rows, algos, metrics, names)]
    written: list[Path] = []
    if plots_dir is not None:
        shown = rows[rows["algo"].isin(algos)]
        written += plot_learning_curves(shown, plots_dir, names)
        for m in metrics:
            written += plot_learning_curves(shown.dropna(subset=[f"metric/{m}"]), plots_dir, names,
                                            value=f"metric/{m}", filename=f"curve_{m}")
        written += plot_per_task_bars(table, plots_dir, names)
        written += plot_aggregate(intervals, plots_dir, names) if intervals is not None else []
        if preset_name == "sweep":
            overrides = [parse_overrides(o) for o in clean["overrides"]]
            swept = sorted({k for items in overrides for k, v in items.items() if _number(v) is not None})
            written += [p for k in swept for p in plot_sweep(clean, algos[0], k, plots_dir, names)]
    if fmt == "csv":
        return to_csv(table)
    style, grid, render = (
        (_MARKDOWN, _markdown_grid, to_markdown) if fmt == "markdown" else (_LATEX, _latex_grid, to_latex)
    )
    parts = [render(table, caption, names)]
    parts += [
        grid(
            [style.escape(h) for h in header],
            [[style.escape(c) for c in r] for r in body],
            style.escape(cap),
            [],
        )
        for cap, header, body in grids
    ]
    parts += [style.comment("Plots: " + ", ".join(map(str, written))) + "\n"] if written else []
    parts += [style.comment(line) + "\n" for line in provenance(dirs)]
    return "\n".join(parts)


def provenance(dirs: Sequence[Path]) -> list[str]:
    """What made the numbers: each run dir's command, git revision, key versions and machine."""
    lines = []
    for d in dirs:
        path, resumes = Path(d) / "manifest.json", Path(d) / "manifest-resumes.jsonl"
        if not path.exists():
            continue
        records = [json.loads(path.read_text())]
        records += [json.loads(line) for line in resumes.read_text().splitlines()] if resumes.exists() else []
        lines += [_provenance_line(d, m, resumed=i > 0) for i, m in enumerate(records)]
    return lines


def _provenance_line(d: Path, m: dict[str, Any], resumed: bool) -> str:
    versions = ", ".join(f"{k} {v}" for k, v in m.get("versions", {}).items()
                         if k in ("rdhrl-harness", "jax", "flax", "mujoco", "ogbench", "ray"))
    machine = m.get("machine", {})
    return (f"{'Resumed' if resumed else 'Run'} {d}: `{m.get('command', '?')}` at git "
            f"{m.get('git_revision', '?')}, started {m.get('started', '?')}; {versions}; "
            f"{machine.get('platform', '?')}, {machine.get('cpus', '?')} CPUs.")
