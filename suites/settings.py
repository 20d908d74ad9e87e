"""Per-(task, algorithm family) settings as data, shared by the suites.

A suite keeps one table of rows `(task pattern, family, fields)`: `task pattern` is an fnmatch
glob over task names, `family` names a set of algorithms by what their configs are, and `fields`
are config overrides. Rows apply in order, later rows winning, so a setting for the hierarchical
family reaches HIQL, HGCBC, RD-HRL, every RD-HRL variant and RD-HGCBC at once, and a family-wide
row can be refined by a later, narrower one.

Families (a config's class decides, so third-party algorithms that reuse a config class join):
  hierarchical      configs derived from `HierarchicalConfig` (HIQL, HGCBC, the RD-HRL family)
  hierarchical-awr  those of them that train a value and use AWR (HIQL and RD-HRL, not HGCBC and
                    RD-HGCBC, whose AWR temperatures are 0 by definition)
  rdhrl             configs derived from `RDHRLConfig` (RD-HRL, its ablations, RD-HGCBC)
  any other string  exactly the algorithm of that name
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from fnmatch import fnmatch
from typing import Any

from harness.registry import get_algorithm

SettingsTable = Sequence[tuple[str, str, Mapping[str, Any]]]


def in_family(algo: str, family: str) -> bool:
    """Whether algorithm `algo` belongs to `family` (see the module docstring)."""
    from algorithms.hiql import HierarchicalConfig  # here, so importing a suite does not import JAX
    from algorithms.rdhrl import RDHRLConfig

    config = next(iter(get_algorithm(algo).configs.values()))
    if family == "hierarchical":
        return isinstance(config, HierarchicalConfig)
    if family == "hierarchical-awr":
        return isinstance(config, HierarchicalConfig) and config.train_value
    if family == "rdhrl":
        return isinstance(config, RDHRLConfig)
    return algo == family


def resolve_settings(table: SettingsTable, task: str, algo: str) -> dict[str, Any]:
    """The merged fields of every row whose pattern matches `task` and whose family holds `algo`."""
    out: dict[str, Any] = {}
    for pattern, family, fields in table:
        if fnmatch(task, pattern) and in_family(algo, family):
            out.update(fields)
    return out
