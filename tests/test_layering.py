"""The layers reach each other only through the registries: the engine (harness/) names no algorithm and
no suite, the suites name no algorithm, and the algorithms name no suite. What two layers share (e.g.
network building blocks) lives in the engine, which both may import."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FORBIDDEN = {  # package -> the top-level packages its modules may not import
    "harness": ("algorithms", "suites"),
    "suites": ("algorithms",),
    "algorithms": ("suites",),
}


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def offenders(package: str) -> dict[str, list[str]]:
    found = {
        str(p.relative_to(ROOT)): sorted(m for m in imported_modules(p) if m.split(".")[0] in FORBIDDEN[package])
        for p in sorted((ROOT / package).rglob("*.py"))
    }
    return {k: v for k, v in found.items() if v}


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_layers_import_only_what_they_may(package: str) -> None:
    assert not offenders(package), f"{package}/ modules import {', '.join(FORBIDDEN[package])}: {offenders(package)}"


def test_the_check_sees_function_level_imports(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from algorithms.common import transition_regions\n    import suites.pointmaze\n")
    assert imported_modules(bad) == {"algorithms.common", "suites.pointmaze"}
