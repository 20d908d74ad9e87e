"""The layers reach each other only through the registries: the engine (harness/) names no algorithm and
no suite, the suites name no algorithm, and the algorithms name no suite. What two layers share (e.g.
network building blocks) lives in the engine, which both may import. The data-generation tools (datagen/)
serve the suites: they may import the engine and the suites, not the algorithms. And no module imports
itself through others: the import graph has no circle."""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FORBIDDEN = {  # package -> the top-level packages its modules may not import
    "harness": ("algorithms", "suites", "datagen"),
    "suites": ("algorithms",),
    "algorithms": ("suites", "datagen"),
    "datagen": ("algorithms",),
}


def _absolute_imports(path: Path) -> Iterator[ast.Import | ast.ImportFrom]:
    """Every absolute import statement of the file, at the top or inside a function."""
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import) or (isinstance(node, ast.ImportFrom) and node.module and node.level == 0):
            yield node


def imported_modules(path: Path) -> set[str]:
    names: set[str] = set()
    for node in _absolute_imports(path):
        names |= {a.name for a in node.names} if isinstance(node, ast.Import) else {node.module}
    return names


def imported_names(path: Path) -> set[str]:
    """`imported_modules`, and `pkg.name` for each `from pkg import name` (a module where `name` is one)."""
    froms = {f"{n.module}.{a.name}" for n in _absolute_imports(path) if isinstance(n, ast.ImportFrom) for a in n.names}
    return imported_modules(path) | froms


def module_name(path: Path, root: Path) -> str:
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(root: Path, packages: tuple[str, ...]) -> dict[str, set[str]]:
    """Module -> the modules of `packages` it imports (top-level and function-level imports alike)."""
    paths = {module_name(p, root): p for package in packages for p in sorted((root / package).rglob("*.py"))}
    return {name: (imported_names(path) & paths.keys()) - {name} for name, path in paths.items()}


def find_cycle(graph: Mapping[str, set[str]]) -> list[str]:
    """A circle of imports (its first module repeated at its end), or [] where there is none."""
    done: set[str] = set()

    def visit(name: str, trail: list[str]) -> list[str]:
        if name in trail:
            return trail[trail.index(name) :] + [name]
        if name in done:
            return []
        for target in sorted(graph[name]):
            if cycle := visit(target, [*trail, name]):
                return cycle
        done.add(name)
        return []

    return next((cycle for name in sorted(graph) if (cycle := visit(name, []))), [])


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


def test_no_import_circle() -> None:
    cycle = find_cycle(import_graph(ROOT, tuple(sorted(FORBIDDEN))))
    assert not cycle, f"import circle: {' -> '.join(cycle)}"


def test_the_circle_check_sees_function_level_and_from_imports(tmp_path: Path) -> None:
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "a.py").write_text("from pkg.b import f\n")
    (tmp_path / "pkg" / "b.py").write_text("def f():\n    from pkg import a\n")
    assert find_cycle(import_graph(tmp_path, ("pkg",))) == ["pkg.a", "pkg.b", "pkg.a"]
    (tmp_path / "pkg" / "b.py").write_text("def f():\n    import pkg\n")  # the package, not pkg.a
    assert find_cycle(import_graph(tmp_path, ("pkg",))) == []
