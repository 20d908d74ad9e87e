"""A summary table as Markdown, LaTeX (booktabs) or CSV, with bold cells and † footnotes; plain tables
(statistics, metrics, curves, goals, costs) and comment lines in the same formats; the caption."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import pandas as pd

from harness.report.columns import DISPLAY_NAMES, MODES, display_label
from harness.report.scores import bold_cells

Grid = tuple[str, list[str], list[list[str]]]  # caption, header, body of a plain table (no bold, no notes)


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
    bold, notes = bold_cells(table), {}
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
            line.append(text if note is None else f"{text} {style.mark(notes.setdefault(note, len(notes) + 1))}")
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


def to_markdown(table: pd.DataFrame, caption: str, names: Mapping[str, str] = DISPLAY_NAMES, decimals: int = 1) -> str:
    """GitHub-flavoured Markdown: the caption line, the table ("86.8 ± 4.6", bold **...**), † footnotes."""
    header, body, footnotes = _table_cells(table, _MARKDOWN, names, decimals)
    return _markdown_grid(header, body, caption, footnotes)


def to_latex(table: pd.DataFrame, caption: str, names: Mapping[str, str] = DISPLAY_NAMES, decimals: int = 1) -> str:
    """A booktabs table environment: cells "$86.8 \\pm 4.6$", bold "$\\mathbf{...}$", names escaped."""
    header, body, footnotes = _table_cells(table, _LATEX, names, decimals)
    return _latex_grid(header, body, _latex_escape(caption), footnotes)


def render_table(table: pd.DataFrame, caption: str, fmt: str, names: Mapping[str, str] = DISPLAY_NAMES) -> str:
    """A summary table in `fmt` ("markdown" or "latex"): `to_markdown` or `to_latex`."""
    return (to_markdown if fmt == "markdown" else to_latex)(table, caption, names)


def render_grid(grid: Grid, fmt: str) -> str:
    """A plain table (caption, header, body) in `fmt` ("markdown" or "latex"), every text escaped."""
    caption, header, body = grid
    style, draw = (_MARKDOWN, _markdown_grid) if fmt == "markdown" else (_LATEX, _latex_grid)
    return draw(
        [style.escape(h) for h in header], [[style.escape(c) for c in r] for r in body], style.escape(caption), []
    )


def comment(text: str, fmt: str) -> str:
    """A line for the reader, not a table: as is in Markdown, a "% " comment in LaTeX."""
    return (_MARKDOWN if fmt == "markdown" else _LATEX).comment(text)


def to_csv(table: pd.DataFrame) -> str:
    """One line per (row, column) cell with every stat and its bold flag (unrounded; raw names)."""
    cells = table.stack(level=1, future_stack=True).astype({"n": "Int64", "n_expected": "Int64"})
    cells["bold"] = bold_cells(table).stack(future_stack=True)
    return cells.reset_index().to_csv(index=False)


def report_caption(scores: pd.DataFrame, mode: str, n_seeds: int) -> str:
    """What the table shows: score definition, statistics, bolding, profiles and run dirs.

    With several run dirs each is named with the algorithms the table takes from it, so a table made
    from ``DIR:ALGO,ALGO`` selections says which dir each column came from.
    """
    what = MODES[mode]
    profiles = sorted(scores["profile"].unique())
    mixed = " (mixed: the table combines profiles)" if len(profiles) > 1 else ""
    return (
        f"Score = {what}; mean ± std (sample std, ddof=1) over {n_seeds} seeds; bold: ≥ 0.97 × the task's "
        "best measured mean; † marks cells with failed, missing or unfinished seeds (see notes). "
        f"Profile: {', '.join(profiles)}{mixed}. Run dirs: {_run_dirs(scores)}."
    )


def _run_dirs(scores: pd.DataFrame) -> str:
    """One run dir: its path. Several: each with its algorithms, as in "D1 (a, b), D2 (c)"."""
    algos = scores.groupby("run_dir")["algo"].unique()
    if len(algos) == 1:
        return str(algos.index[0])
    return ", ".join(f"{d} ({', '.join(sorted(a))})" for d, a in algos.items())
