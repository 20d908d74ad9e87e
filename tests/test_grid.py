"""`harness run`: a smoke grid completes cleanly, survives SIGKILL, stops on SIGTERM with a resume hint,
isolates failing cells, rejects bad input, holds its run dir against a second driver and records each
cell's data and the package set."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness import grid
from harness.errors import HarnessError
from harness.results import load_failures, load_results
from tests.helpers import ROOT, SMOKE, harness

TASKS = "pointmaze-medium-navigate,pointmaze-medium-stitch"


def rows_of(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted((out / "rows").glob("*/*.json"))}


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory: pytest.TempPathFactory, session_home: Path) -> tuple[Path, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("grid") / "run"
    proc = harness(
        "run", "--tasks", TASKS, "--algos", "gcbc,hgcbc", "--seeds", "1", "--out", str(out), "--memory", "0.25", *SMOKE
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out, proc


@pytest.fixture(scope="module")
def smoke_grid(smoke_run: tuple[Path, subprocess.CompletedProcess]) -> Path:
    return smoke_run[0]


def test_the_grid_starts_without_a_fork_warning(smoke_run: tuple[Path, subprocess.CompletedProcess]) -> None:
    """Ray forks its processes before any algorithm plugin (whose import may start JAX's threads) loads:
    no "os.fork() was called ... JAX is multithreaded" RuntimeWarning, nor any other."""
    stderr = smoke_run[1].stderr
    assert "RuntimeWarning" not in stderr and "os.fork()" not in stderr, stderr[-2000:]


def test_a_run_prints_its_price_first(smoke_run: tuple[Path, subprocess.CompletedProcess]) -> None:
    lines = smoke_run[1].stderr.splitlines()
    assert lines[0].startswith("estimate: 4 cells to run, 2 at a time on this machine: about "), lines[:3]


def test_manifest_records_each_cells_data(smoke_grid: Path) -> None:
    from harness.data.dataset import fingerprint
    from harness.registry import get_suite

    manifest = json.loads((smoke_grid / "manifest.json").read_text())
    for task in TASKS.split(","):
        expected = fingerprint(get_suite("pointmaze").dataset(task, "smoke"))
        entries = [e for e in manifest["cells"].values() if e["cell"]["task"] == task]
        assert len(entries) == 2 and all(e["data"] == expected for e in entries)
        assert expected["arrays"].startswith("blake2b:") and expected["inputs"] == {}  # pointmaze: no input file
    assert len({e["data"]["arrays"] for e in manifest["cells"].values()}) == 2  # one hash per task


def test_manifest_records_whether_the_packages_are_the_locked_set(smoke_grid: Path) -> None:
    from harness.environment import lock_status

    manifest = json.loads((smoke_grid / "manifest.json").read_text())
    assert manifest["lock"]["file"] == "requirements.lock"
    assert manifest["lock"]["locked"] == lock_status()["locked"]  # this venv, compared with the lock


def test_smoke_grid_writes_every_row(smoke_grid: Path) -> None:
    rows = load_results([smoke_grid])
    assert len(rows) == 2 * 2 * 2  # tasks x algos x evaluations
    assert set(rows["step"]) == {100, 200}
    assert rows.groupby("cell_id")["final"].sum().eq(1).all()
    manifest = json.loads((smoke_grid / "manifest.json").read_text())
    assert {"command", "git_revision", "versions", "machine", "cells"} <= set(manifest)
    from harness.environment import numerics

    assert manifest["machine"]["numerics"] == numerics()  # the code paths the cells inherited
    assert manifest["seed_group"] == 1  # the CPU default
    assert len(manifest["cells"]) == 4 and "config" in next(iter(manifest["cells"].values()))


def test_resume_with_a_changed_budget_is_refused(smoke_grid: Path) -> None:
    args = [a if a != "200" else "300" for a in SMOKE]  # --steps 300: same cells, another budget
    proc = harness("run", "--tasks", TASKS, "--algos", "gcbc,hgcbc", "--seeds", "1", "--out", str(smoke_grid), *args)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and "was started with another config or budget" in lines[0]


def test_a_field_added_since_a_cell_started_resumes_at_its_default_only(tmp_path: Path) -> None:
    """A cell whose manifest predates a config field (here RD-HRL's ti_project, dropped from the record) resumes
    with the field at its default; at another value, or with a recorded field changed, it is refused."""
    import dataclasses

    from harness.cell import Budget
    from harness.registry import get_algorithm
    from harness.results import Cell, ResultsStore

    cell = Cell("pointmaze", "pointmaze-medium-navigate", "rdhrl", 0, "smoke")
    config, budget = get_algorithm("rdhrl").config("smoke"), Budget(200, 100, 1)
    earlier = grid.manifest([cell], {cell.cell_id: config}, {cell.cell_id: budget}, ["run"])
    del earlier["cells"][cell.cell_id]["config"]["ti_project"]
    store = ResultsStore(tmp_path)
    store.write_manifest(json.loads(json.dumps(earlier, default=str)))

    def resume(cfg: object) -> None:
        configs = {cell.cell_id: cfg}
        grid.check_resumable(store, grid.manifest([cell], configs, {cell.cell_id: budget}, ["run"]), configs)

    resume(config)
    for changed in ({"ti_project": "nearest-entry"}, {"batch_size": 3}):
        with pytest.raises(HarnessError, match="was started with another config or budget"):
            resume(dataclasses.replace(config, **changed))


FRESH_WORKERS = """
import os, sys
from pathlib import Path
import ray
from harness import grid
ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
task = ray.remote(**grid.task_options(grid.GridOptions(out=Path("."))))(lambda: os.getpid())
print(len({ray.get(task.remote()) for _ in range(3)}))
"""


def test_a_cell_resumed_on_other_data_is_refused_naming_the_numerics_it_was_made_under(tmp_path: Path) -> None:
    """Generated data differ in their bits under another OpenBLAS kernel or numpy SIMD dispatch: the refusal says
    under which each was made where both are recorded, says what the bits depend on where only today's is, and
    adds nothing for data the harness did not generate."""
    from harness.grid import check_same_data
    from harness.results import ResultsStore

    there = {"numpy_simd": "X86_V3 X86_V4", "openblas": "SkylakeX"}
    here = {"numpy_simd": "X86_V3 X86_V4", "openblas": "Haswell"}

    def record(arrays: str, made_with: dict | None) -> dict:
        data = {"arrays": arrays, "inputs": {}} | ({"made_with": made_with} if made_with else {})
        return {"cells": {"t__a__seed0": {"data": data}}}

    store = ResultsStore(tmp_path)
    (tmp_path / "manifest.json").write_text(json.dumps(record("blake2b:old", there)))
    check_same_data(store, record("blake2b:old", here))  # the same bits: resumes
    with pytest.raises(HarnessError) as refused:
        check_same_data(store, record("blake2b:new", here))
    assert "was started on other data (dataset blake2b:old, now blake2b:new)" in str(refused.value)
    assert (
        "made under numpy_simd X86_V3 X86_V4, openblas SkylakeX; here under numpy_simd X86_V3 X86_V4, "
        "openblas Haswell: set OPENBLAS_CORETYPE / NPY_DISABLE_CPU_FEATURES to match" in str(refused.value)
    )
    (tmp_path / "manifest.json").write_text(json.dumps(record("blake2b:old", None)))  # recorded before made_with
    with pytest.raises(HarnessError, match=r"depend on OpenBLAS's kernel and numpy's SIMD dispatch; here: numpy_simd"):
        check_same_data(store, record("blake2b:new", here))
    with pytest.raises(HarnessError) as user_file:
        check_same_data(store, record("blake2b:new", None))
    assert "OpenBLAS" not in str(user_file.value) and str(user_file.value).endswith("changed since; use a new --out")


def test_cell_workers_keep_the_xla_flags_set_here(monkeypatch: pytest.MonkeyPatch) -> None:
    from harness.grid import _thread_env

    monkeypatch.delenv("XLA_FLAGS", raising=False)
    assert _thread_env(1)["XLA_FLAGS"] == "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_max_isa=AVX2")
    assert _thread_env(2)["XLA_FLAGS"] == (
        "--xla_cpu_max_isa=AVX2 --xla_cpu_multi_thread_eigen=true intra_op_parallelism_threads=2"
    )


def test_each_cell_task_starts_in_a_fresh_worker_process() -> None:
    """grid.task_options: with one CPU, three tasks in a row run in three processes (Ray would otherwise reuse
    its one worker, and a cell would inherit what the previous cell left in memory). In its own interpreter, as
    `harness run` starts Ray: before any JAX thread runs."""
    proc = subprocess.run([sys.executable, "-c", FRESH_WORKERS], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split()[-1] == "3" and "os.fork()" not in proc.stderr, proc.stderr[-2000:]


def comparable_rows(out: Path) -> dict[str, dict]:
    """Each row of a run dir (by its path under rows/) without what depends on when and where it ran."""
    volatile = lambda k: k in ("wall_time_s", "node") or k.startswith("time/")  # noqa: E731
    return {k: {f: v for f, v in json.loads(b).items() if not volatile(f)} for k, b in rows_of(out).items()}


def test_a_held_then_killed_grid_refuses_a_second_driver_resumes_and_repeats_its_rows(
    smoke_grid: Path, tmp_path: Path
) -> None:
    """The smoke grid's four cells again, one core each, in a new run dir. While the first driver runs, a
    second on the same --out is refused in one line naming the first (host, pid, start time). The first is
    SIGKILLed with its Ray processes part-way; a re-run resumes, keeps every finished row byte-identical,
    completes the grid and releases the run dir. The cells finished before the kill give the smoke grid's
    rows, every field but the times and the node (scores, per-task scores, training metrics)."""
    out = tmp_path / "killed"
    args = ["run", "--tasks", TASKS, "--algos", "gcbc,hgcbc", "--seeds", "1", "--out", str(out), "--cpus", "1", *SMOKE]
    first = subprocess.Popen(
        [sys.executable, "-m", "harness.cli", *args],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.time() + 300
    while not (out / "driver.json").exists() and first.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    second = harness(*args)
    line = _one_line(second)
    assert second.returncode == 2 and "is held by a running driver" in line, line
    assert f"host {socket.gethostname()}, pid {first.pid}, started " in line and f"kill {first.pid}" in line
    assert not (out / "manifest-resumes.jsonl").exists()  # the refused driver recorded nothing
    while time.time() < deadline and not list((out / "done").glob("*.json")):
        time.sleep(0.5)
    os.killpg(first.pid, signal.SIGKILL)  # the driver and its local Ray processes die at once
    first.wait()
    before = rows_of(out)
    done_cells = {p.name.removesuffix(".json") for p in (out / "done").glob("*.json")}
    assert done_cells and len(done_cells) < 4, "the kill should land part-way through the grid"
    resumed = harness(*args)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    after = rows_of(out)
    finished = {k: v for k, v in before.items() if Path(k).parent.name in done_cells}  # rows/<cell_id>/<step>.json
    assert len(finished) == 2 * len(done_cells), sorted(before)  # both evaluations of every finished cell
    assert all(after[k] == v for k, v in finished.items())  # byte-identical
    assert len(after) == 4 * 2 and len(load_results([out])) == 8  # all cells complete, no duplicates
    assert not (out / "driver.json").exists()
    again = {k: v for k, v in comparable_rows(out).items() if k in finished}
    smoke = comparable_rows(smoke_grid)
    assert again and all(again[k] == smoke[k] for k in again), sorted(again)
    # the rows compared are not constant: every row has training metrics, and no two rows share them
    # (smoke scores are mostly 0 in both runs, so the scores alone would prove little)
    metrics = [tuple(sorted((f, v) for f, v in row.items() if f.startswith("metric/"))) for row in again.values()]
    assert all(metrics) and len(set(metrics)) == len(metrics), metrics


def test_sigterm_interrupts_the_block_as_ctrl_c_does_and_the_handler_comes_back() -> None:
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt), grid.sigterm_as_interrupt():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises at once; reaching the end of the sleep fails the test
    assert signal.getsignal(signal.SIGTERM) is before


@pytest.mark.slow  # ~1-2 min: a smoke grid on a local Ray, stopped part-way and resumed
def test_a_sigterm_stops_the_driver_with_a_resume_hint_and_the_rerun_finishes(
    tmp_path: Path, session_home: Path
) -> None:
    """SIGTERM to the driver alone (as `kill PID` or a scheduler sends it, after `ray.init` put in its own
    handler): the driver shuts its Ray down, says how to resume and exits 130; the same command finishes."""
    out = tmp_path / "terminated"
    args = ["run", "--tasks", TASKS, "--algos", "gcbc,hgcbc", "--seeds", "1", "--out", str(out), "--cpus", "1", *SMOKE]
    first = subprocess.Popen([sys.executable, "-m", "harness.cli", *args], cwd=ROOT, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while time.time() < deadline and not list((out / "done").glob("*.json")):
        time.sleep(0.5)
    first.send_signal(signal.SIGTERM)
    stderr = first.communicate(timeout=120)[1]
    assert first.returncode == 130, stderr[-2000:]
    assert stderr.splitlines()[-1] == "harness: interrupted; re-run the same command to resume"
    assert not (out / "driver.json").exists() and len(list((out / "done").glob("*.json"))) < 4
    resumed = harness(*args)
    assert resumed.returncode == 0 and len(list((out / "done").glob("*.json"))) == 4, resumed.stderr[-2000:]


@pytest.mark.slow  # a Ray grid of 3 seeds x 2 tasks (about 3.5 min of a worker): run with -m slow
def test_diverged_cells_and_seeds_fail_alone_and_the_others_finish(tmp_path: Path, session_home: Path) -> None:
    """One grid, seed groups of 2 over seeds 0-2: `nan-at` diverges in every seed, both in a group ([0, 1]) and
    alone ([2]); `nan-seed` diverges in seed 1 only, inside its group, whose seed 0 and whose other task (seed 2)
    finish. Each failure is recorded with its reason and step; the rows written before it stay."""
    out = tmp_path / "nan"
    plugins = ("nan-at=tests.nan_plugin:NAN_AT", "nan-seed=tests.nan_plugin:NAN_ONE_SEED")
    env = {"HARNESS_PLUGINS": ";".join(f"harness.algorithms:{p}" for p in plugins), "PYTHONPATH": str(ROOT)}
    args = ["--algos", "nan-at,nan-seed", "--seed-list", "0,1,2", "--seed-group", "2", "--out", str(out)]
    proc = harness("run", "--tasks", "pointmaze-medium-navigate", *args, *SMOKE, env=env)
    assert proc.returncode == 1  # some cell failed
    assert "4 Ray tasks; seed groups of up to 2 (--seed-group)" in proc.stderr
    assert json.loads((out / "manifest.json").read_text())["seed_group"] == 2
    failures = load_failures([out]).sort_values(["algo", "seed"])
    failed = [("nan-at", 0), ("nan-at", 1), ("nan-at", 2), ("nan-seed", 1)]
    assert list(zip(failures["algo"], failures["seed"])) == failed
    assert set(failures["step"]) == {150}
    assert all("actor_loss = nan at step 150" in reason for reason in failures["reason"])
    for cell_id in failures["cell_id"]:
        log = (out / "logs" / f"{cell_id}.log").read_text()
        assert "Diverged: training diverged: actor_loss = nan at step 150" in log, cell_id
    rows = load_results([out])
    finals = rows[rows["final"]]
    assert sorted(zip(finals["algo"], finals["seed"])) == [("nan-seed", 0), ("nan-seed", 2)]
    assert set(rows[~rows["final"]]["step"]) == {100} and len(rows) == 6 + 2  # every cell's step-100 row stays


@pytest.mark.parametrize(
    "args, expected",
    [
        (["--suite", "nosuch", "--algos", "gcbc"], "unknown suite 'nosuch'; valid choices: "),
        (["--suite", "pointmaze", "--algos", "nosuch"], "unknown algorithm 'nosuch'; valid choices: "),
        (["--suite", "pointmaze", "--algos", "gcbc", "--tasks", "pointmaze-nosuch-navigate"], "unknown task"),
        (["--suite", "pointmaze", "--algos", "gcbc", "--set", "gcbc.lr"], "malformed --set"),
        (["--suite", "pointmaze", "--algos", "gcbc", "--set", "gcbc.nosuch=1"], "gcbc has no config field 'nosuch'"),
        (["--suite", "pointmaze", "--algos", "gcbc", "--set", "gcbc.batch_size=big"], "bad value 'big'"),
        (["--suite", "pointmaze", "--algos", "gcbc", "--memory", "-1"], "--memory -1: the memory a cell reserves"),
    ],
)
def test_bad_input_is_one_clear_line(
    args: list[str], expected: str, tmp_path: Path, session_home: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """In this process (`harness.cli.main`, what the command runs; the test below runs one case as a process)."""
    from harness.cli import main

    assert main(["run", *args, "--out", str(tmp_path / "x")]) == 2
    stderr = capsys.readouterr().err
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and expected in lines[0], stderr
    assert not (tmp_path / "x").exists()  # nothing written, and a hold taken before a config error released


def test_a_bad_input_is_one_line_from_the_harness_process(tmp_path: Path) -> None:
    """The command itself: exit status 2, one line on stderr (no traceback, nothing printed at import)."""
    out = tmp_path / "x"
    proc = harness("run", "--suite", "pointmaze", "--algos", "gcbc", "--set", "gcbc.nosuch=1", "--out", str(out))
    line = _one_line(proc)  # and no traceback
    assert proc.returncode == 2 and line.startswith("harness: error: gcbc has no config field 'nosuch'"), line
    assert not out.exists()


def test_a_reservation_no_node_can_hold_is_refused_before_any_cell_waits_on_it() -> None:
    """Ray would hold such a cell back for ever; the largest live node is what counts, a dead one is not."""
    gib = grid.GIB
    nodes = [{"Alive": True, "Resources": {"memory": 6 * gib}}, {"Alive": False, "Resources": {"memory": 64 * gib}}]
    grid.check_memory_fits(6, nodes)
    with pytest.raises(HarnessError, match=r"--memory 8: no node .* has 8 GiB .* \(the largest has 6.0 GiB\)"):
        grid.check_memory_fits(8, nodes)


def _one_line(proc: subprocess.CompletedProcess) -> str:
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


def test_a_hold_whose_process_is_gone_is_taken_over(smoke_grid: Path, tmp_path: Path) -> None:
    """A driver killed without releasing its hold (its pid no longer runs): the next one says so and goes on."""
    out = tmp_path / "run"
    shutil.copytree(smoke_grid, out)
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    hold = {"host": socket.gethostname(), "pid": int(gone.stdout), "started": "2026-01-01T00:00:00+0000"}
    (out / "driver.json").write_text(json.dumps(hold))
    args = ["run", "--tasks", TASKS, "--algos", "gcbc,hgcbc", "--seeds", "1", "--out", str(out), *SMOKE]
    proc = harness(*args)
    assert proc.returncode == 0, proc.stderr[-2000:]
    notice = proc.stderr.splitlines()[0]
    assert f"(host {socket.gethostname()}, pid {gone.stdout.strip()}, started 2026-01-01" in notice
    assert "whose process is gone; taking it over" in notice and not (out / "driver.json").exists()


def test_a_hold_from_another_host_is_taken_over_only_when_asked(smoke_grid: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    shutil.copytree(smoke_grid, out)
    hold = {"host": "elsewhere", "pid": os.getpid(), "started": "2026-01-01T00:00:00+0000", "command": "harness run"}
    (out / "driver.json").write_text(json.dumps(hold))
    args = ["run", "--tasks", TASKS, "--algos", "gcbc,hgcbc", "--seeds", "1", "--out", str(out), *SMOKE]
    refused = harness(*args)
    line = _one_line(refused)
    assert refused.returncode == 2 and "held by a driver on another host (host elsewhere, pid" in line
    assert "cannot check whether it still runs" in line and "--take-over" in line
    forced = harness(*args, "--take-over")
    assert forced.returncode == 0, forced.stderr[-2000:]
    assert "which --take-over says is gone; taking it over" in forced.stderr and not (out / "driver.json").exists()


def test_sweep_axes_expand_cells() -> None:
    from harness.grid import expand_cells

    cells = expand_cells(
        "pointmaze",
        ["pointmaze-medium-stitch"],
        ["hiql", "gcbc"],
        [0, 1],
        "smoke",
        ["hiql.waysteps=10,25,50", "all.batch_size=32"],
    )
    hiql = [c for c in cells if c.algo == "hiql"]
    assert len(hiql) == 3 * 2 and len(cells) == 3 * 2 + 2
    assert {dict(c.overrides)["waysteps"] for c in hiql} == {"10", "25", "50"}
    assert len({c.cell_id for c in cells}) == len(cells)


def test_git_revision_is_dirty_for_code_not_for_reports(tmp_path: Path) -> None:
    def git(*args: str) -> None:
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path, check=True)

    (tmp_path / "reports").mkdir()
    (tmp_path / "code.py").write_text("a = 1\n")
    (tmp_path / "reports" / "rows.json").write_text("{}\n")
    git("init", "-q")
    git("add", ".")
    git("commit", "-q", "-m", "init")
    clean = grid.git_revision(tmp_path)
    assert len(clean) == 40 and not clean.endswith("-dirty")
    (tmp_path / "reports" / "rows.json").write_text('{"step": 1}\n')  # a grid writing a committed run dir
    assert grid.git_revision(tmp_path) == clean
    (tmp_path / "code.py").write_text("a = 2\n")
    assert grid.git_revision(tmp_path) == clean + "-dirty"


def test_the_run_plan_groups_the_unfinished_cells_and_records_k(monkeypatch: pytest.MonkeyPatch) -> None:
    """`run_plan`: each cell's budget (the flags over its profile's), seed groups of --seed-group formed from the
    unfinished cells only, K in the record; `grid_line` says so; `share_inputs` makes one `prepare` for cells
    whose prepare reads the same fields (an lr sweep; another n_clusters makes another) and puts each task's
    dataset once. (The record's manifest is the smoke grid's tests'.)"""
    sets = ["rdhrl.lr=1e-4,3e-4", "rdhrl.n_clusters=10,20"]
    cells = grid.expand_cells("pointmaze", ["pointmaze-medium-navigate"], ["rdhrl"], [0, 1, 2], "smoke", sets)
    todo = [c for c in cells if (c.seed, dict(c.overrides)["lr"]) != (0, "1e-4")]  # two cells finished
    configs = grid.resolve_configs(cells)
    opts = grid.GridOptions(out=Path("."), seed_group=2, train_steps=300, eval_every=150)
    monkeypatch.setattr(grid, "manifest", lambda cells, configs, budgets, argv: {"cells": dict.fromkeys(budgets)})
    plan = grid.run_plan(cells, configs, todo, opts, ["run"])
    assert set(plan.budgets) == {c.cell_id for c in cells}
    assert {(b.train_steps, b.eval_every) for b in plan.budgets.values()} == {(300, 150)}
    assert [[c.seed for c in g] for g in plan.groups] == [[1, 2], [1, 2], [0, 1], [2], [0, 1], [2]]
    assert plan.record["seed_group"] == 2 and set(plan.record["cells"]) == {c.cell_id for c in cells}
    line = "grid: 12 cells, 10 to run in 6 Ray tasks; seed groups of up to 2 (--seed-group)"
    assert grid.grid_line(plan, cells, todo) == line
    monkeypatch.setattr(grid, "prepare", lambda algo, data, config: ("prepared", config.n_clusters))
    puts: list[object] = []
    datasets, prepared = grid.share_inputs(todo, configs, {c.task: "data" for c in todo}, puts.append)
    assert puts == ["data", ("prepared", 10), ("prepared", 20)] and len(prepared) == len(todo)


def test_a_group_is_resubmitted_retries_times_and_more_after_a_lost_node() -> None:
    assert grid.retry_limit(0, node_lost=False) == 0 and grid.retry_limit(2, node_lost=False) == 2
    assert grid.retry_limit(2, node_lost=True) == 2 + grid.NODE_LOSS_RETRIES
