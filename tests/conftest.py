"""Shared fixtures: an isolated $HARNESS_HOME and small real datasets generated once per session."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# Fixtures that train a grid (or make data) once: every test that uses one runs in the same xdist worker
# (`--dist loadgroup`), so the fixture is built once per session, not once per worker.
SHARED_WORK = ("plugin_beside_hiql_and_rdhrl", "smoke_run", "killed_grid", "alone_and_grouped", "smoke", "finished_run")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        shared = [name for name in SHARED_WORK if name in getattr(item, "fixturenames", ())]
        if shared:
            item.add_marker(pytest.mark.xdist_group(shared[0]))


@pytest.fixture(scope="session")
def session_home(tmp_path_factory: pytest.TempPathFactory) -> Path:
    home = tmp_path_factory.mktemp("harness_home")
    os.environ["HARNESS_HOME"] = str(home)
    return home


@pytest.fixture(scope="session")
def medium_navigate(session_home: Path):  # noqa: ANN201
    """pointmaze-medium-navigate at the smoke profile (40 episodes x 200 transitions), generated here."""
    from suites.pointmaze import SUITE

    return SUITE.generate("pointmaze-medium-navigate", "smoke")


@pytest.fixture(scope="session")
def medium_stitch(session_home: Path):  # noqa: ANN201
    from suites.pointmaze import SUITE

    return SUITE.generate("pointmaze-medium-stitch", "smoke")


@pytest.fixture(scope="session")
def plugin_beside_hiql_and_rdhrl(tmp_path_factory: pytest.TempPathFactory, session_home: Path) -> Path:
    """One smoke grid on pointmaze-medium-navigate, one seed each of HIQL, the example PyTorch plugin
    (registered through HARNESS_PLUGINS) and two RD-HRL cells with the categorical TI head, one holding g^TI
    for 5 steps and one re-planning it every step: `harness report` finds the plugin's column in it,
    `harness rollouts` replays its RD-HRL checkpoints and `harness reevaluate` turns the first RD-HRL cell
    into the second (tests/test_reevaluate.py). One grid for all three keeps the default suite short."""
    from tests.test_grid import SMOKE, harness
    from tests.test_report_columns import TORCH_PLUGIN

    out = tmp_path_factory.mktemp("plugin") / "run"
    algos = "hiql,rdhrl,torch-gcbc"
    rdhrl = ["--set", "rdhrl.ti_head=categorical", "--set", "rdhrl.ti_hold_steps=5,0"]
    proc = harness(
        "run",
        "--tasks",
        "pointmaze-medium-navigate",
        "--algos",
        algos,
        *rdhrl,
        "--out",
        str(out),
        *SMOKE,
        env=TORCH_PLUGIN,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out
