"""The grid cost model (harness/cost.py): rates, sizes, schedule, the dry-run's price and the running
grid's remaining time, on hand-made cases; and the shipped rates against the committed cells' costs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from harness.cell import Budget
from harness.cost import (
    CellCost,
    Measurement,
    Plan,
    Rates,
    estimate,
    fit_rates,
    load_rates,
    run_measurements,
    size_factor,
    slots_for,
)
from harness.grid import GIB, GridOptions, cell_resources
from harness.results import Cell

ROOT = Path(__file__).resolve().parent.parent


class Config:
    def __init__(self, batch_size: int, hidden: tuple[int, ...]) -> None:
        self.batch_size, self.value_hidden_dims, self.actor_hidden_dims = batch_size, hidden, hidden


def measurement(
    cell_id: str, algo: str, step: int, train_s: float, eval_s: float, evals: int, wall_s: float
) -> Measurement:
    return Measurement(cell_id, "pointmaze", "pm-a", algo, step, 2.0, train_s, eval_s, evals, 10, 1.0, wall_s)


def test_size_factor_is_one_at_the_reference_and_grows_sublinearly() -> None:
    assert size_factor(Config(128, (256, 256))) == pytest.approx(1.0)
    # batch 1024 and 3x512: 8 x 8 = 64 times the arithmetic, 64^0.85 times the time
    assert size_factor(Config(1024, (512, 512, 512))) == pytest.approx(64**0.85)
    assert size_factor(object()) == 1.0  # a plugin's config without those fields counts as the reference


def test_fit_takes_medians_and_a_cell_cost_adds_its_parts() -> None:
    rates = fit_rates(
        [
            measurement("a", "hiql", 1000, 10.0, 30.0, 3, 0.0),
            measurement("b", "hiql", 1000, 20.0, 60.0, 3, 0.0),
            measurement("c", "hiql", 1000, 60.0, 90.0, 3, 0.0),
            measurement("d", "gcbc", 1000, 1.0, 60.0, 3, 0.0),
        ]
    )
    assert rates.update_s == {"pointmaze/gcbc": 0.001, "pointmaze/hiql": 0.02}  # hiql: median of 0.01, 0.02, 0.06
    assert rates.round_s == {"pointmaze/pm-a/gcbc": 2.0, "pointmaze/pm-a/hiql": 2.0}  # (30, 60, 90) s / (3 x 10)
    cost = rates.cell_cost("pointmaze", "pm-a", "hiql", 2.0, 5000, 4, 5)
    assert (cost.setup_s, cost.train_s, cost.eval_s) == (2.0, pytest.approx(200.0), 40.0)
    # a variant without rates of its own is priced at its family's; an unknown task at the suite's
    assert rates.cell_cost("pointmaze", "pm-b", "hiql-x", 1.0, 1000, 1, 1).total_s == pytest.approx(2 + 20 + 2)
    # an algorithm known in another suite at its rate there
    assert rates.cell_cost("antmaze", "am", "gcbc", 1.0, 1000, 0, 1).train_s == pytest.approx(1.0)


def test_a_run_dirs_rates_replace_the_shipped_ones() -> None:
    shipped = Rates(
        {"pointmaze/hiql": 0.01, "antmaze/hiql": 0.05}, {"pointmaze/pm-a/hiql": 1.0}, {"pointmaze/hiql": 1.0}
    )
    mine = Rates({"pointmaze/hiql": 0.03}, {}, {}, source="run")
    both = shipped.updated(mine)
    assert both.update_s == {"pointmaze/hiql": 0.03, "antmaze/hiql": 0.05} and both.round_s == shipped.round_s


def test_the_schedule_packs_longest_first_on_the_free_slot() -> None:
    costs = {k: CellCost(0.0, s, 0.0) for k, s in zip("abcd", (3.0, 2.0, 2.0, 1.0))}
    est = estimate(costs, 2)
    assert (est.cell_s, est.wall_s, est.slots) == (8.0, 4.0, 2)
    assert estimate(costs, 1).wall_s == 8.0 and estimate(costs, 8).wall_s == 3.0
    assert estimate(costs, 8).slots == 4  # no more at a time than there are cells
    assert slots_for({"CPU": 1}, {"CPU": 2}) == 2 and slots_for({"CPU": 2}, {"CPU": 2}) == 1
    assert slots_for({"CPU": 4}, {"CPU": 2}) == 1 and slots_for({"GPU": 1}, {"CPU": 2}) == 1  # no GPU known: one


def test_a_node_runs_no_more_cells_than_its_memory_holds() -> None:
    """16 CPUs and 20 GiB of Ray memory: 16 cells that reserve nothing, 2 that reserve 8 GiB each."""
    node = {"CPU": 16.0, "GPU": 1.0, "memory": 20.0 * GIB}
    assert slots_for(cell_resources(GridOptions(out=Path("."))), node) == 16
    assert slots_for(cell_resources(GridOptions(out=Path("."), memory_gb=8)), node) == 2
    assert (
        slots_for(cell_resources(GridOptions(out=Path("."), gpus=0.25, memory_gb=4)), node) == 4
    )  # GPUs: 4, memory: 5


def write_run(root: Path, cell_id: str, step: int, train_s: float, wall_s: float) -> None:
    """A run dir whose one cell (pointmaze pm-a, hiql, evaluated every 5k) has a row at `step`."""
    cell = {"budget": {"train_steps": 10000, "eval_every": 5000, "eval_episodes": 10, "chunk": 1000}, "config": {}}
    (root / "rows" / cell_id).mkdir(parents=True)
    (root / "manifest.json").write_text(json.dumps({"cells": {cell_id: cell}}))
    row = {"suite": "pointmaze", "task": "pm-a", "algo": "hiql", "step": step, "score": 0.0, "wall_time_s": wall_s}
    row |= {"time/setup_s": 0.0, "time/train_s": train_s, "time/eval_s": 0.0}
    (root / "rows" / cell_id / f"{step:010d}.json").write_text(json.dumps(row))


def test_remaining_time_uses_the_runs_own_rates_and_what_each_cell_spent(tmp_path: Path) -> None:
    cells = [Cell("pointmaze", "pm-a", "hiql", seed, "cpu") for seed in (0, 1)]
    budgets = {c.cell_id: Budget(train_steps=10000, eval_every=5000, eval_episodes=10) for c in cells}
    sizes = {c.cell_id: 1.0 for c in cells}
    shipped = Rates({"pointmaze/hiql": 0.001}, {"pointmaze/pm-a/hiql": 0.0}, {"pointmaze/hiql": 0.0})
    plan = Plan(cells, budgets, sizes, shipped, 1, "here")
    assert plan.remaining_s(tmp_path, []) == pytest.approx(2 * 10.0)  # nothing measured: 10k updates x 1 ms each
    write_run(tmp_path, cells[0].cell_id, 5000, train_s=50.0, wall_s=50.0)  # this run trains at 10 ms per update
    [m] = run_measurements(tmp_path)
    assert (m.step, m.evals, m.episodes, m.wall_s) == (5000, 1, 10, 50.0)
    # seed 0 costs 100 s at the run's rate and has spent 50; seed 1 has not started: 100 s
    assert plan.remaining_s(tmp_path, []) == pytest.approx(50.0 + 100.0)
    assert plan.remaining_s(tmp_path, [cells[0].cell_id]) == pytest.approx(100.0)
    assert "1 at a time here: about 150 s (150 s of cell time" in plan.lines(0.0, tmp_path)[0]  # a resumed run's price
    assert Plan(cells, budgets, sizes, shipped, 2, "here").remaining_s(tmp_path, []) == pytest.approx(100.0)


def test_the_progress_lines_say_how_long_is_left(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from harness.progress import GridProgress
    from harness.results import ResultsStore

    cells = [Cell("pointmaze", "pm-a", "hiql", seed, "cpu") for seed in (0, 1)]
    budgets = {c.cell_id: Budget(train_steps=10000, eval_every=5000, eval_episodes=10) for c in cells}
    shipped = Rates({"pointmaze/hiql": 0.001}, {"pointmaze/pm-a/hiql": 0.0}, {"pointmaze/hiql": 0.0})
    store = ResultsStore(tmp_path)
    write_run(tmp_path, cells[0].cell_id, 10000, train_s=150.0, wall_s=150.0)  # done, at 15 ms per update
    store.mark_done(cells[0], {})
    view = GridProgress(store, cells, plan=Plan(cells, budgets, {c.cell_id: 1.0 for c in cells}, shipped, 1, "here"))
    view.refresh(running=[cells[1]])
    printed = " ".join(capsys.readouterr().err.split())  # rich wraps at the terminal's width
    assert "(1/2 done, 0 failed; about 150 s left)" in printed  # seed 1: 10k x 15 ms = 150 s


def test_the_dry_run_prints_the_price_first_and_sends_a_huge_grid_elsewhere() -> None:
    args = ["run", "--suite", "pointmaze", "--tasks", "pointmaze-large-navigate", "--algos", "hiql,rdhrl"]
    proc = subprocess.run(
        [sys.executable, "-m", "harness.cli", *args, "--seeds", "5", "--profile", "paper", "--dry-run"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("estimate: 10 cells to run, 2 at a time on this machine: about"), lines[0]
    assert "beyond one machine" in lines[1] and "--address" in lines[1]
    assert len(lines) == 12 and all(" min  budget " in line for line in lines[2:])


def test_the_shipped_rates_price_committed_cells_within_30_percent() -> None:
    """The model against committed cells' recorded costs (the fit includes them; benchmarks/cost_model.py
    check does it leaving each run dir out): most cells of both suites within ±30 %."""
    rates = load_rates()
    errors: dict[str, list[float]] = {}
    for run in ("main-pointmaze", "main-antmaze-medium", "main-antmaze-large"):
        for m in run_measurements(ROOT / "reports" / "runs" / run):
            cost = rates.cell_cost(m.suite, m.task, m.algo, m.size, m.step, m.evals, m.episodes)
            errors.setdefault(m.suite, []).append(cost.total_s / m.wall_s - 1)
    for suite, errs in errors.items():
        assert sum(abs(e) <= 0.3 for e in errs) >= 0.6 * len(errs) >= 6, (suite, sorted(errs))
