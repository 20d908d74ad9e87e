"""A grid resolves each cell's config once (`harness.grid.resolve_configs`); every later use reads that."""

from __future__ import annotations

from collections import Counter
from typing import Any

import pytest

import harness.grid
from harness import cli
from harness.cell import resolve_config
from harness.results import Cell


def test_a_dry_run_resolves_each_cells_config_once(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    calls: Counter[str] = Counter()

    def counted(cell: Cell) -> Any:
        calls[cell.cell_id] += 1
        return resolve_config(cell)

    monkeypatch.setattr(harness.grid, "resolve_config", counted)
    args = ["run", "--suite", "pointmaze", "--tasks", "pointmaze-medium-navigate", "--algos", "gcbc,hiql"]
    assert cli.main([*args, "--seeds", "2", "--set", "hiql.waysteps=10,25", "--profile", "smoke", "--dry-run"]) == 0
    printed = [line.split()[0] for line in capsys.readouterr().out.splitlines() if "__seed" in line]
    assert len(printed) == 6 and calls == Counter(printed)  # gcbc x 2 seeds, hiql x 2 waysteps x 2 seeds
