"""Published numbers of a registered paper as extra "X (published)" columns of a summary table."""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping

import numpy as np
import pandas as pd

from harness.errors import HarnessError
from harness.paper import Paper, find_preset
from harness.registry import papers, suites
from harness.report.columns import (
    DISPLAY_NAMES,
    PUBLISHED,
    STATS,
    as_number,
    measured_keys,
    parse_overrides,
    split_key,
)
from harness.report.scores import task_rows, transpose_table
from harness.suite import StandsInForPublished


def _paper_task(task: str, paper_tasks: Iterable[str]) -> str | None:
    """Our task name -> the paper's, ignoring case, a version suffix and a D4RL prefix ("D4RL/env/task-v1"
    and "env-task-v2" -> "env-task"); None if the paper does not report it."""
    name = re.sub(r"-v\d+$", "", task.lower().replace("/", "-")).removeprefix("d4rl-")
    return {t.lower(): t for t in paper_tasks}.get(name)


def stand_ins(scores: pd.DataFrame) -> dict[str, str]:
    """Our task -> the published task its data stand in for (`harness.suite.StandsInForPublished`), for the
    tasks of `scores` (a `final_scores` frame: its suite and task columns) whose registered suite says so."""
    registered, found = suites(), {}
    for suite_name, task in scores[["suite", "task"]].drop_duplicates().itertuples(index=False):
        suite = registered.get(suite_name)
        published = suite.published_task(task) if isinstance(suite, StandsInForPublished) else None
        if published is not None:
            found[task] = published
    return found


def _paper_column(key: str, paper: Paper) -> str | None:
    """The paper's column for one of ours: the algorithm's display name, or "P = 60" for algo[field=60] when
    the paper calls that config field P (`Paper.sweep_parameters`)."""
    algo, overrides = split_key(key)
    if not overrides:
        return DISPLAY_NAMES.get(algo)
    items = parse_overrides(overrides)
    if len(items) != 1:
        return None
    ((name, value),) = items.items()
    parameter, number = paper.sweep_parameters.get((algo, name)), as_number(value)
    return None if parameter is None or number is None else f"{parameter} = {number:g}"


def reference_source(preset: str, reference: str = "paper") -> tuple[Paper, tuple[str, ...]]:
    """The paper and tables behind `--reference`: "paper" is the preset's own paper and its tables; any other
    name is a registered paper (entry-point group `harness.papers`, e.g. "ogbench"), all of its tables.
    An unknown name is a one-line HarnessError."""
    if reference == "paper":
        paper, chosen = find_preset(preset)
        return paper, chosen.tables
    registered = papers()
    if reference not in registered:
        raise HarnessError(f"unknown reference {reference!r}; valid choices: paper, {', '.join(registered)}")
    return registered[reference], tuple(registered[reference].reference["tables"])


def _published(
    key: str, paper: Paper, tables: Iterable[str], tasks: Iterable[str], stand_in: Mapping[str, str]
) -> dict[str, dict[str, float | None]]:
    column, found = _paper_column(key, paper), {}
    for table in tables:
        scores = paper.reference["tables"][table]["scores"].get(column, {})
        for task in tasks:
            entry = scores.get(_paper_task(stand_in.get(task, task), scores) or "")
            if entry is not None and task not in found:
                found[task] = entry
    return found


def add_reference(
    table: pd.DataFrame, preset: str, reference: str = "paper", stand_in: Mapping[str, str] | None = None
) -> pd.DataFrame:
    """Append published numbers as "X (published)" columns, for the measured columns they report.

    Numbers come from `reference_source(preset, reference)`'s tables (for "paper": `Preset.tables`), first
    match per task; a task in `stand_in` (`stand_ins`) gets its published task's number. Tasks the paper does
    not report stay NaN, and a column the paper never reports for these tasks is not added. Published cells
    have n = n_expected = NaN (never marked) and are not part of bolding.
    """
    if table.index.name == "algo":
        return transpose_table(add_reference(transpose_table(table), preset, reference, stand_in))
    paper, tables = reference_source(preset, reference)
    added: dict[tuple[str, str], pd.Series] = {}
    for key in measured_keys(table["mean"].columns):
        found = _published(key, paper, tables, table.index, stand_in or {})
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


def reference_caption(
    preset: str, table: pd.DataFrame, reference: str = "paper", stand_in: Mapping[str, str] | None = None
) -> str:
    """The caption sentence for the published columns `add_reference` added (or did not), naming the rows
    whose published number is that of the task their data stand in for."""
    paper, tables = reference_source(preset, reference)
    rows = task_rows(table)
    published = [k for k in rows["mean"].columns if k.endswith(PUBLISHED)]
    if not published:
        return f"The {paper.title} reports none of these tasks for these columns, so no published column is shown."
    numbered = ", ".join(t.replace("table", "Table ") for t in tables if re.fullmatch(r"table\d+", t))
    caption = (
        f"Published columns: {paper.title}{f' ({numbered})' if numbered else ''}, mean ± std as printed; they are "
        "not bolded and do not count in the task's maximum."
    )
    stand_in, shown = stand_in or {}, rows["mean"][published].notna().any(axis=1)
    stood = [f"{task} ({stand_in[task]})" for task in rows.index if task in stand_in and shown[task]]
    if stood:
        caption += (
            f" Tasks {', '.join(stood)}: the published number is the paper's on the task in brackets, on its own "
            "file; these tasks' data are made here by that task's protocol, so the two are separate measurements."
        )
    return caption
