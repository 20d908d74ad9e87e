"""`harness list configs`: the config every task x algorithm cell of a suite gets at the `cpu` and `paper`
profiles, as Markdown (reports/configs.md is its committed output, reports/make-configs.sh makes it).

A cell's config comes from the plugin's defaults, then its profile, then the suite's per-task settings rows, then
`--set`; each one here is `harness.cell.resolve_config`'s, the function every cell's run calls, without `--set`.
The plugin's defaults are its `paper` profile: the config it is built from, which its `cpu` and `smoke` profiles
change (every built-in's). Only the fields that differ from them are shown, per task and profile; the defaults
themselves once, per config class. Nothing is generated, traced or compiled: the configs are dataclasses.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

from harness.cell import resolve_config
from harness.plugin import Algorithm
from harness.results import Cell
from harness.suite import Suite

PROFILES = ("cpu", "paper")  # the profiles listed, per task
DEFAULTS = "paper"  # the profile that holds a plugin's defaults
UNCHANGED = "·"  # a table cell whose field is at the plugin's default


def changed_fields(config: Any, defaults: Any) -> dict[str, Any]:
    """The fields of `config` whose value differs from `defaults`' (a config of the same class), in field order."""
    values = {f.name: getattr(config, f.name) for f in dataclasses.fields(config)}
    return {name: value for name, value in values.items() if value != getattr(defaults, name)}


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def task_changes(suite: Suite, algo: Algorithm) -> dict[tuple[str, str], dict[str, Any]]:
    """(task, profile) -> the fields of that cell's resolved config that differ from the plugin's defaults."""
    defaults = algo.config(DEFAULTS)
    return {
        (task, profile): changed_fields(resolve_config(Cell(suite.name, task, algo.name, 0, profile)), defaults)
        for task in suite.tasks
        for profile in PROFILES
    }


def grouped(changes: Mapping[tuple[str, str], Mapping[str, Any]]) -> dict[tuple[str, str], list[str]]:
    """(profile, the changed fields' text) -> the tasks whose config at that profile changes exactly those, in
    task order: tasks that run the same config share a row."""
    groups: dict[tuple[str, str], list[str]] = {}
    for (task, profile), fields in changes.items():
        groups.setdefault((profile, repr(sorted(fields.items()))), []).append(task)
    return groups


def changes_table(
    changes: Mapping[tuple[str, str], Mapping[str, Any]], tasks: Sequence[str], order: Sequence[str]
) -> list[str]:
    """A row per profile and set of tasks with the same config, a column per field any row changes, in `order`
    (the config's field order; UNCHANGED where that row keeps the default); "every task" where a row holds all
    of `tasks`."""
    fields = [name for name in order if any(name in changed for changed in changes.values())]
    rows = []
    for (profile, _), members in grouped(changes).items():
        changed = changes[(members[0], profile)]
        names = "every task" if len(members) == len(tasks) else ", ".join(members)
        rows.append([names, profile, *(str(changed[f]) if f in changed else UNCHANGED for f in fields)])
    return markdown_table(["tasks", "profile", *fields], rows)


def suite_section(suite: Suite, algos: Mapping[str, Algorithm]) -> list[str]:
    """A suite's tables: per algorithm, the fields each task and profile changes from the plugin's defaults."""
    lines = [f"## {suite.name}", ""]
    for name, algo in algos.items():
        order = [f.name for f in dataclasses.fields(algo.config(DEFAULTS))]
        lines += [f"### {suite.name}: {name}", "", *changes_table(task_changes(suite, algo), suite.tasks, order), ""]
    return lines


def code_default(f: dataclasses.Field[Any]) -> str:
    """A config field's default as its class declares it ("required" where it declares none)."""
    return "required" if f.default is dataclasses.MISSING else str(f.default)


def defaults_section(algos: Mapping[str, Algorithm]) -> list[str]:
    """The plugins' defaults, one table per config class: a row per field, its class's code default, then a column
    per plugin of that class (UNCHANGED where the plugin keeps the code default)."""
    by_class: dict[type, list[Algorithm]] = {}
    for algo in algos.values():
        by_class.setdefault(type(algo.config(DEFAULTS)), []).append(algo)
    lines = ["## The plugins' defaults (their `paper` profiles)", ""]
    for cls, members in by_class.items():
        configs = [algo.config(DEFAULTS) for algo in members]
        rows = []
        for f in dataclasses.fields(cls):
            default = code_default(f)
            values = [str(getattr(config, f.name)) for config in configs]
            rows.append([f.name, default, *(UNCHANGED if v == default else v for v in values)])
        header = ["field", "code default", *(algo.name for algo in members)]
        lines += [f"### {cls.__name__} ({cls.__module__})", "", *markdown_table(header, rows), ""]
    return lines


def configs_markdown(suites: Sequence[Suite], algos: Mapping[str, Algorithm]) -> str:
    """The whole listing: a title, the plugins' defaults once, then per suite and algorithm the fields that differ."""
    head = [
        "# Resolved configs per suite, task, algorithm and profile",
        "",
        "Made by `harness list configs` (reports/make-configs.sh; tests/test_configs_doc.py checks it is current).",
        "A cell's config is the plugin's defaults, then its profile, then the suite's per-task settings rows (then",
        "`--set`, not shown). Each table below lists only the fields that differ from the plugin's defaults, per task",
        f"and profile ({UNCHANGED}: at the default there); the defaults come first.",
        "",
    ]
    body = [line for suite in suites for line in suite_section(suite, algos)]
    return "\n".join([*head, *defaults_section(algos), *body]).rstrip() + "\n"
