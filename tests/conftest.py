"""Shared fixtures: an isolated $HARNESS_HOME and small real datasets generated once per session."""

from __future__ import annotations

import os
from pathlib import Path

import pytest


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
    """One smoke grid on pointmaze-medium-navigate, one seed each of HIQL, RD-HRL and the example PyTorch
    plugin (registered through HARNESS_PLUGINS): `harness report` finds the plugin's column in it and
    `harness rollouts` replays its RD-HRL checkpoints."""
    from tests.test_grid import SMOKE, harness
    from tests.test_report_columns import TORCH_PLUGIN

    out = tmp_path_factory.mktemp("plugin") / "run"
    algos = "hiql,rdhrl,torch-gcbc"
    proc = harness(
        "run", "--tasks", "pointmaze-medium-navigate", "--algos", algos, "--out", str(out), *SMOKE, env=TORCH_PLUGIN
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out
