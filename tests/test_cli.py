"""The `harness` command line: listing, data commands, the example plugin, one-line errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.test_grid import SMOKE, harness


def test_list_shows_every_builtin_with_a_description() -> None:
    out = harness("list", "algorithms").stdout
    for name in ("gcbc", "gciql", "hiql", "hgcbc"):
        line = next(line for line in out.splitlines() if line.split()[0] == name)
        assert len(line.split(maxsplit=1)[1]) > 10
    assert "pointmaze" in harness("list", "suites").stdout
    tasks = harness("list", "tasks", "--suite", "pointmaze").stdout
    assert "pointmaze-ultra-stitch" in tasks and len(tasks.splitlines()) == 8


def test_example_plugin_is_listed_and_trains_a_smoke_cell(tmp_path: Path, session_home: Path) -> None:
    from harness.registry import algorithms

    if "torch-gcbc" not in algorithms():
        pytest.skip("examples/torch_gcbc is not installed (./setup.sh installs it)")
    assert "torch-gcbc" in harness("list", "algorithms").stdout
    proc = harness("run", "--tasks", "pointmaze-medium-navigate", "--algos", "torch-gcbc", "--seeds", "1",
                   "--out", str(tmp_path / "run"), *SMOKE)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert len(list((tmp_path / "run" / "rows").glob("*/*.json"))) == 2


def test_data_commands(tmp_path: Path, session_home: Path) -> None:
    gen = harness("data", "generate", "pointmaze-large-stitch", "--profile", "smoke")
    assert gen.returncode == 0 and "transitions" in gen.stdout
    info = harness("data", "info", "pointmaze-large-stitch", "--profile", "smoke").stdout
    assert "episodes      200" in info and "goal dims     [0, 1]" in info
    plot = tmp_path / "plot.png"
    assert harness("data", "plot", "pointmaze-large-stitch", "--profile", "smoke", "--out", str(plot)).returncode == 0
    assert plot.stat().st_size > 10_000
    regions = harness("data", "regions", "pointmaze-large-stitch", "--profile", "smoke", "--n-clusters", "30",
                      "--out", str(tmp_path / "regions.png"))
    assert regions.returncode == 0 and "N = 30 clusters" in regions.stdout and (tmp_path / "regions.png").exists()


@pytest.mark.parametrize("args, expected", [
    (["data", "info", "pointmaze-tiny-navigate"], "unknown task 'pointmaze-tiny-navigate'; valid choices:"),
    (["list", "tasks", "--suite", "nosuch"], "unknown suite 'nosuch'; valid choices:"),
    (["report", "/nonexistent/run"], "is not a run directory"),
])
def test_bad_input_is_one_line(args: list[str], expected: str) -> None:
    proc = harness(*args)
    assert proc.returncode != 0
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and expected in lines[0], proc.stderr


def test_truncated_hdf5_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A corrupt antmaze-ultra file placed by the user: exit != 0, one line naming the file."""
    import h5py
    import numpy as np

    from suites.antmaze import ultra_path

    monkeypatch.setenv("HARNESS_HOME", str(tmp_path / "home"))
    path = ultra_path("diverse")
    path.parent.mkdir(parents=True)
    with h5py.File(path, "w") as f:
        for key, shape in [("observations", (5000, 29)), ("actions", (5000, 8)), ("rewards", (5000,)),
                           ("terminals", (5000,)), ("timeouts", (5000,))]:
            f[key] = np.zeros(shape, np.float32)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    proc = harness("data", "info", "antmaze-ultra-diverse")
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode != 0 and len(lines) == 1 and str(path) in lines[0], proc.stderr
