"""Algorithms, suites and papers are plugins found through entry points; built-ins register the same way."""

from __future__ import annotations

import os
from functools import cache
from importlib.metadata import EntryPoint, entry_points
from typing import Any

from harness.errors import HarnessError

ALGORITHM_GROUP = "harness.algorithms"
SUITE_GROUP = "harness.suites"
PAPER_GROUP = "harness.papers"


def _extra_entry_points(group: str) -> list[EntryPoint]:
    """Unpackaged plugins for development and tests: HARNESS_PLUGINS="group:name=module:attr;..."."""
    out = []
    for item in filter(None, os.environ.get("HARNESS_PLUGINS", "").split(";")):
        head, _, value = item.partition("=")
        grp, _, name = head.rpartition(":")
        if grp == group:
            out.append(EntryPoint(name=name, value=value, group=group))
    return out


@cache
def _plugins(group: str) -> dict[str, Any]:
    found: dict[str, Any] = {}
    for ep in [*entry_points(group=group), *_extra_entry_points(group)]:
        try:
            found[ep.name] = ep.load()
        except Exception as exc:  # a broken third-party plugin must not take the harness down
            raise HarnessError(f"plugin {ep.name!r} ({ep.value}) in {group} failed to load: {exc}") from exc
    return dict(sorted(found.items()))


def _unknown(kind: str, name: str, valid: list[str]) -> HarnessError:
    return HarnessError(f"unknown {kind} {name!r}; valid choices: {', '.join(valid) or '(none installed)'}")


def _lookup(group: str, kind: str, name: str) -> Any:
    plugins = _plugins(group)
    if name not in plugins:
        raise _unknown(kind, name, list(plugins))
    return plugins[name]


def algorithms() -> dict[str, Any]:
    return _plugins(ALGORITHM_GROUP)


def suites() -> dict[str, Any]:
    return _plugins(SUITE_GROUP)


def papers() -> dict[str, Any]:
    return _plugins(PAPER_GROUP)


def get_algorithm(name: str) -> Any:
    return _lookup(ALGORITHM_GROUP, "algorithm", name)


def get_suite(name: str) -> Any:
    return _lookup(SUITE_GROUP, "suite", name)


def suite_of_task(task: str) -> Any:
    """The suite that declares `task` (task names are unique across suites)."""
    for suite in suites().values():
        if task in suite.tasks:
            return suite
    every = [t for s in suites().values() for t in s.tasks]
    raise HarnessError(f"unknown task {task!r}; valid choices: {', '.join(every)}")
