"""The engine (harness/) names no algorithm and no suite: it reaches them only through the registries."""

from __future__ import annotations

import ast
from pathlib import Path

ENGINE = Path(__file__).resolve().parent.parent / "harness"
FORBIDDEN = ("algorithms", "suites")


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_engine_imports_no_algorithm_or_suite() -> None:
    offenders = {
        str(p.relative_to(ENGINE.parent)): sorted(m for m in imported_modules(p) if m.split(".")[0] in FORBIDDEN)
        for p in sorted(ENGINE.rglob("*.py"))
    }
    offenders = {k: v for k, v in offenders.items() if v}
    assert not offenders, f"engine modules import plugins directly: {offenders}"


def test_the_check_sees_function_level_imports(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from algorithms.common import transition_regions\n    import suites.pointmaze\n")
    assert imported_modules(bad) == {"algorithms.common", "suites.pointmaze"}
