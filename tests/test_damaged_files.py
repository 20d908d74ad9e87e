"""Every file the harness reads, damaged, and every bad argument: one line naming it and what to do.

One finished smoke run (`finished_run`) is copied for each damage; `harness run` (a re-run of its command),
`harness report` and `harness rollouts` are then called in this process on the copy: each exits non-zero with
one line on stderr naming the damaged file (or rebuilds cleanly), never with a traceback (any other exception
fails the test), and leaves every other row byte for byte as it was and the damaged file where it was."""

from __future__ import annotations

import dataclasses
import io
import pickle
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.errors import HarnessError
from harness.results import ResultsStore
from tests.helpers import SMOKE

TASK = "pointmaze-medium-navigate"
CELL = f"{TASK}__gcbc__seed0"
RUN = ["run", "--tasks", TASK, "--algos", "gcbc", "--seeds", "1", *SMOKE]  # the finished run's command, less --out


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory: pytest.TempPathFactory, session_home: Path) -> Path:
    """The run dir `harness run RUN --out DIR` leaves, made here without Ray (what the grid's driver and its one
    Ray task do, in this process): one finished smoke cell (rows at steps 100 and 200, their checkpoints, its
    done marker), plus a failed marker of a cell of another grid, as `harness report` reads them."""
    from harness.cell import budget_for, prepare, run_group
    from harness.data.dataset import fingerprint
    from harness.grid import expand_cells, manifest, resolve_configs, with_data
    from harness.registry import get_algorithm, get_suite

    out = tmp_path_factory.mktemp("damage") / "run"
    (cell,) = expand_cells("pointmaze", [TASK], ["gcbc"], [0], "smoke")
    configs, budget = resolve_configs([cell]), budget_for(cell, 200, 100, 1)
    dataset, store = get_suite("pointmaze").dataset(TASK, "smoke"), ResultsStore(out)
    record = manifest([cell], configs, {cell.cell_id: budget}, [*RUN, "--out", str(out)])
    store.write_manifest({**with_data(record, [cell], {TASK: fingerprint(dataset)}), "seed_group": 1})
    run_group([cell], store, dataset, prepare(get_algorithm("gcbc"), dataset, configs[cell.cell_id]), budget)
    assert store.is_done(cell) and len(store.written_steps(cell)) == 2
    (out / "failed").mkdir()
    (out / "failed" / f"{TASK}__gcbc__seed1.json").write_text('{"cell": {"algo": "gcbc"}, "reason": "test"}\n')
    return out


def files_of(run: Path) -> dict[str, bytes]:
    return {str(p.relative_to(run)): p.read_bytes() for p in sorted(run.rglob("*")) if p.is_file()}


def rows_of(run: Path) -> dict[str, bytes]:
    return {name: data for name, data in files_of(run).items() if name.startswith("rows/")}


def one_line(capsys: pytest.CaptureFixture[str], argv: list[str], named: str) -> str:
    """Run the CLI: a non-zero exit and exactly one line on stderr, which names `named`; that line."""
    code = main(argv)
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code != 0 and len(err) == 1 and named in err[0] and "Traceback" not in err[0], (code, err)
    return err[0]


TRUNCATE: Callable[[bytes], bytes] = lambda data: data[: len(data) // 2]  # noqa: E731
GARBAGE: Callable[[bytes], bytes] = lambda data: b"\x00\xffgarbage"  # noqa: E731
JSON_LIST: Callable[[bytes], bytes] = lambda data: b"[1, 2]\n"  # noqa: E731
WAYS = {"truncated": TRUNCATE, "not JSON": GARBAGE, "wrong shape": JSON_LIST}
ROW = f"rows/{CELL}/0000000100.json"
JSON_FILES = {  # file -> (commands that read it, what its line says it is)
    ROW: (("run", "report"), "row"),
    f"rows/{CELL}/0000000200.json": (("run", "report"), "row"),
    "manifest.json": (("run", "report"), "manifest"),
    f"done/{CELL}.json": (("run",), "done marker"),
    f"failed/{TASK}__gcbc__seed1.json": (("report",), "failed marker"),
}


def damaged_copy(finished_run: Path, tmp_path: Path, name: str, damage: Callable[[bytes], bytes]) -> Path:
    run = tmp_path / "run"
    shutil.copytree(finished_run, run)
    (run / name).write_bytes(damage((run / name).read_bytes()))
    return run


def argv_of(command: str, run: Path) -> list[str]:
    return [*RUN, "--out", str(run)] if command == "run" else ["report", str(run)]


@pytest.mark.parametrize("way", WAYS)
@pytest.mark.parametrize("name", JSON_FILES)
def test_a_damaged_json_file_is_one_line_and_nothing_else_changes(
    finished_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, way: str
) -> None:
    run = damaged_copy(finished_run, tmp_path, name, WAYS[way])
    before = files_of(run)
    commands, what = JSON_FILES[name]
    for command in commands:
        line = one_line(capsys, argv_of(command, run), str(run / name))
        assert f"{what} {run / name} is damaged" in line and "; " in line.partition(" is damaged ")[2], line
    assert files_of(run) == before  # the damaged file kept, every row byte for byte, nothing written


def test_a_row_of_the_wrong_values_is_refused(
    finished_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A row whose score is not a number gives no number: refused, named, never scored."""
    run = damaged_copy(finished_run, tmp_path, ROW, lambda data: data.replace(b'"score": ', b'"score": "x", "s": '))
    for command in ("run", "report"):
        assert "its score is 'x', not a number" in one_line(capsys, argv_of(command, run), str(run / ROW))


def test_a_finished_cells_missing_last_row_is_named(
    finished_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = damaged_copy(finished_run, tmp_path, ROW, lambda data: data)
    last = run / "rows" / CELL / "0000000200.json"
    last.unlink()
    before = rows_of(run)
    assert "is damaged (missing)" in one_line(capsys, argv_of("run", run), str(last))
    assert rows_of(run) == before and not last.exists()


@pytest.mark.parametrize("way", ["truncated line", "wrong shape"])
def test_a_damaged_resume_record_is_one_line(
    finished_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], way: str
) -> None:
    run = damaged_copy(finished_run, tmp_path, "manifest.json", lambda data: data)
    record = (run / "manifest.json").read_text().strip()
    line = record[: len(record) // 2] if way == "truncated line" else '{"cells": 3}'
    (run / "manifest-resumes.jsonl").write_text(record + "\n" + line + "\n")
    before = files_of(run)
    for command in ("run", "report"):
        assert "line 2 of" in one_line(capsys, argv_of(command, run), str(run / "manifest-resumes.jsonl"))
    assert files_of(run) == before


def test_a_damaged_hold_is_taken_over_with_a_notice(
    finished_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """driver.json cut short (its driver died writing it? it is never half-written): a clean take-over."""
    run = damaged_copy(finished_run, tmp_path, "manifest.json", lambda data: data)
    (run / "driver.json").write_text('{"host": ')
    rows = rows_of(run)
    assert main([*RUN, "--out", str(run)]) == 0
    err = capsys.readouterr().err
    about = [line for line in err.splitlines() if "driver.json" in line]
    assert len(about) == 1 and "unreadable driver.json; taking it over" in about[0] and "Traceback" not in err, err
    assert rows_of(run) == rows and not (run / "driver.json").exists()


PICKLE_WAYS = {"truncated": TRUNCATE, "not a pickle": GARBAGE, "wrong shape": lambda _: pickle.dumps([1, 2])}


@pytest.mark.parametrize("way", PICKLE_WAYS)
def test_a_damaged_checkpoint_is_one_line(
    finished_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], way: str
) -> None:
    name = f"checkpoints/{CELL}/step-200.pkl"
    run = damaged_copy(finished_run, tmp_path, name, PICKLE_WAYS[way])
    argv = ["rollouts", str(run), "--cell", CELL, "--step", "200", "--out", str(tmp_path / "r.png")]
    line = one_line(capsys, argv, str(run / name))
    assert f"done/{CELL}.json" in line and "re-run the same command" in line
    assert not (tmp_path / "r.png").exists()


def test_damaged_shipped_and_cached_files_are_named(tmp_path: Path) -> None:
    """The cost rates, the ant expert and a cached dataset, each truncated, not its format, or of the wrong
    shape: one HarnessError naming the file (the dataset cache is then made again: tests/test_pointmaze.py)."""
    from harness.cost import RATES_PATH, load_rates
    from harness.data.dataset import GoalDataset
    from suites.ant_expert import ant_expert_path, load_expert

    empty_npz = io.BytesIO()
    np.savez(empty_npz, other=np.zeros(2))
    cases = [
        (RATES_PATH, load_rates, [TRUNCATE, GARBAGE, JSON_LIST], "cost rates"),
        (ant_expert_path(), load_expert, [TRUNCATE, GARBAGE], "ant expert"),
        (None, GoalDataset.load_npz, [GARBAGE, lambda _: empty_npz.getvalue()], "cached dataset"),
    ]
    for source, read, ways, what in cases:
        for i, way in enumerate(ways):
            path = tmp_path / f"{what.replace(' ', '_')}{i}{source.suffix if source else '.npz'}"
            path.write_bytes(way(source.read_bytes() if source else b""))
            with pytest.raises(HarnessError) as caught:
                read(path)
            assert str(path) in str(caught.value) and "\n" not in str(caught.value), caught.value
    missing = tmp_path / "absent.json"
    with pytest.raises(HarnessError, match="cost rates .*absent.json is damaged \\(missing\\)"):
        load_rates(missing)


DRY = ["run", "--suite", "pointmaze", "--tasks", TASK, "--profile", "smoke", "--dry-run"]


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--algos", "gcbc", "--eval-episodes", "0"], "--eval-episodes 0: a score needs at least 1 episode"),
        (["--algos", "gcbc", "--steps", "-1"], "--steps -1: training takes at least 1 step"),
        (["--algos", "gcbc", "--eval-every", "0"], "--eval-every 0: evaluations are at least 1 training step"),
        (["--algos", "hiql", "--set", "hiql.lr=-1"], "hiql: lr must be > 0; got -1.0"),
        (["--algos", "hiql", "--set", "hiql.lr=0"], "hiql: lr must be > 0; got 0.0"),
        (["--algos", "gcbc", "--set", "gcbc.batch_size=0"], "gcbc: batch_size must be >= 1; got 0"),
        (["--algos", "hiql", "--set", "hiql.discount=0"], "hiql: discount must be in (0, 1]; got 0.0"),
        (["--algos", "hiql", "--set", "hiql.discount=1.01"], "hiql: discount must be in (0, 1]; got 1.01"),
        (["--algos", "hiql", "--set", "hiql.expectile=1"], "hiql: expectile must be in (0, 1); got 1.0"),
        (["--algos", "rdhrl", "--set", "rdhrl.te_expectile=0"], "rdhrl: te_expectile must be in (0, 1); got 0.0"),
        (["--algos", "gciql", "--set", "gciql.tau=0"], "gciql: tau must be in (0, 1]; got 0.0"),
        (["--algos", "gciql", "--set", "gciql.tau=1.5"], "gciql: tau must be in (0, 1]; got 1.5"),
    ],
)
def test_a_number_that_cannot_mean_anything_is_one_line(
    capsys: pytest.CaptureFixture[str], args: list[str], expected: str
) -> None:
    one_line(capsys, [*DRY, *args], expected)


def test_a_plugin_with_a_meaningless_number_fails_to_load() -> None:
    """The ranges are the config's own validation: a plugin's profile with lr = 0 breaks the contract."""
    from harness.registry import get_algorithm

    gcbc = get_algorithm("gcbc")
    with pytest.raises(HarnessError, match="breaks the plugin contract: configs\\['smoke'\\].*lr must be > 0"):
        dataclasses.replace(gcbc, configs={**gcbc.configs, "smoke": dataclasses.replace(gcbc.configs["smoke"], lr=0.0)})


def test_unusable_paths_are_one_line_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    a_file = tmp_path / "a-file"
    a_file.write_text("")
    grid = ["run", "--suite", "pointmaze", "--tasks", TASK, "--algos", "gcbc", "--profile", "smoke"]
    one_line(capsys, [*grid, "--out", str(a_file)], f"--out {a_file}: it is a file, not a directory")
    one_line(capsys, [*grid, "--out", str(a_file / "run")], f"--out {a_file / 'run'}: {a_file} is a file")
    one_line(capsys, ["report", str(tmp_path), "--plots", str(a_file / "p")], f"--plots {a_file / 'p'}: {a_file}")
    monkeypatch.setenv("HARNESS_HOME", str(a_file / "home"))
    one_line(capsys, ["data", "generate", TASK, "--profile", "smoke"], f"HARNESS_HOME {a_file / 'home'}: {a_file}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]  # nothing made
