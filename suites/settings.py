"""Per-(task, algorithm family) settings as data, shared by the suites.

A suite keeps one table of rows `(task pattern, family, fields)`: `task pattern` is an fnmatch
glob over task names, `family` names a settings family that algorithms declare
(`harness.plugin.Algorithm.families`) or one algorithm's name, and `fields` are config overrides.
Rows apply in order, later rows winning, so a setting for the hierarchical family reaches HIQL,
HGCBC, RD-HRL, every RD-HRL variant and RD-HGCBC at once, and a family-wide row can be refined by a
later, narrower one.

The families the built-in algorithms declare:
  hierarchical      HIQL, HGCBC, the RD-HRL family (they share HierarchicalConfig's fields)
  hierarchical-awr  those of them that train a value and use AWR (HIQL and RD-HRL, not HGCBC and
                    RD-HGCBC, whose AWR temperatures are 0 by definition)
  rdhrl             RD-HRL, its ablations, RD-HGCBC
A third-party algorithm takes a family's rows by declaring it (its config must then have the fields).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from fnmatch import fnmatch
from typing import Any

from harness.registry import algorithms, get_algorithm

SettingsTable = Sequence[tuple[str, str, Mapping[str, Any]]]


def in_family(algo: str, family: str) -> bool:
    """Whether a row addressed to `family` reaches algorithm `algo`: `algo` declares it, or it is `algo`'s name."""
    return family == algo or family in get_algorithm(algo).families


def resolve_settings(table: SettingsTable, task: str, algo: str) -> dict[str, Any]:
    """The merged fields of every row whose pattern matches `task` and whose family holds `algo`."""
    out: dict[str, Any] = {}
    for pattern, family, fields in table:
        if fnmatch(task, pattern) and in_family(algo, family):
            out.update(fields)
    return out


def unknown_families(table: SettingsTable) -> list[str]:
    """The families `table` names that no registered algorithm declares and that name no algorithm (typos)."""
    known = {family for algo in algorithms().values() for family in algo.families} | set(algorithms())
    return sorted({family for _, family, _ in table} - known)
