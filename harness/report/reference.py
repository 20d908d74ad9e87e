"""Published numbers of a registered paper as extra "X (published)" columns of a summary table."""

from __future__ import annotations

import re
from collections.abc import Iterable

import numpy as np
import pandas as pd

from harness.paper import Paper, Preset, find_preset
from harness.report.columns import (
    DISPLAY_NAMES,
    PUBLISHED,
    STATS,
    _measured,
    _number,
    _split_key,
    parse_overrides,
)
from harness.report.scores import _task_rows, _transpose


def _paper_task(task: str, paper_tasks: Iterable[str]) -> str | None:
    """Our task name -> the paper's, ignoring case, a version suffix and a D4RL prefix ("D4RL/env/task-v1"
    and "env-task-v2" -> "env-task"); None if the paper does not report it."""
    name = re.sub(r"-v\d+$", "", task.lower().replace("/", "-")).removeprefix("d4rl-")
    return {t.lower(): t for t in paper_tasks}.get(name)


def _paper_column(key: str, paper: Paper) -> str | None:
    """The paper's column for one of ours: the algorithm's display name, or "P = 60" for algo[field=60] when
    the paper calls that config field P (`Paper.sweep_parameters`)."""
    algo, overrides = _split_key(key)
    if not overrides:
        return DISPLAY_NAMES.get(algo)
    items = parse_overrides(overrides)
    if len(items) != 1:
        return None
    ((name, value),) = items.items()
    parameter, number = paper.sweep_parameters.get((algo, name)), _number(value)
    return None if parameter is None or number is None else f"{parameter} = {number:g}"


def _published(key: str, paper: Paper, preset: Preset, tasks: Iterable[str]) -> dict[str, dict[str, float | None]]:
    column, found = _paper_column(key, paper), {}
    for table in preset.tables:
        scores = paper.reference["tables"][table]["scores"].get(column, {})
        for task in tasks:
            entry = scores.get(_paper_task(task, scores) or "")
            if entry is not None and task not in found:
                found[task] = entry
    return found


def add_reference(table: pd.DataFrame, preset: str) -> pd.DataFrame:
    """Append the numbers of the preset's paper as "X (published)" columns, for the measured columns it reports.

    Numbers come from the preset's tables (`Preset.tables`), first match per task; tasks the paper does not
    report stay NaN, and a column the paper never reports for these tasks is not added. Published cells
    have n = n_expected = NaN (never marked) and are not part of bolding.
    """
    if table.index.name == "algo":
        return _transpose(add_reference(_transpose(table), preset))
    paper, chosen = find_preset(preset)
    added: dict[tuple[str, str], pd.Series] = {}
    for key in _measured(table["mean"].columns):
        found = _published(key, paper, chosen, table.index)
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
    paper, chosen = find_preset(preset)
    if not any(k.endswith(PUBLISHED) for k in _task_rows(table)["mean"].columns):
        return f"The {paper.title} reports none of these tasks for these columns, so no published column is shown."
    tables = ", ".join(t.replace("table", "Table ") for t in chosen.tables)
    return (
        f"Published columns: {paper.title} ({tables}), mean ± std as printed; they are not bolded and do not "
        "count in the task's maximum."
    )
