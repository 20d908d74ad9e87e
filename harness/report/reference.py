"""Published numbers of the paper as extra "X (published)" columns of a summary table."""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from harness.report.columns import (
    DISPLAY_NAMES,
    PUBLISHED,
    STATS,
    _check,
    _measured,
    _number,
    _split_key,
    parse_overrides,
)
from harness.report.scores import _task_rows, _transpose

# Column sets mirroring the paper's tables (algorithms of our registry); "sweep" = one algo's overrides.
PRESETS: dict[str, list[str] | None] = {
    "main": ["gcbc", "gciql", "hgcbc", "hiql", "rdhrl"],
    "ablation": ["hiql", "rdhrl-tre", "rdhrl-hp", "rdhrl-te", "rdhrl-cu", "rdhrl"],
    "hgcbc": ["hgcbc", "rdhgcbc"],
    "diagnosis": ["hiql", "rdhrl-paper", "rdhrl"],  # RD-HRL's decision-level target choices (not a paper table)
    "sweep": None,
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
REFERENCE_PATH = Path(__file__).parent.parent / "reference" / "rdhrl_paper.json"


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

