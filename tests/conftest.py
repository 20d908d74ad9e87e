"""Shared fixtures: an isolated $HARNESS_HOME, small real datasets generated once per session, and the grouping of
the tests that share a grid's work (`tests.helpers.shared_work`)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import pytest
from pytest import FixtureDef

from tests.helpers import SHARED_WORK, SMOKE, harness, shared_work


def work_group(fixtures: Mapping[str, Sequence[FixtureDef]]) -> str | None:
    """The xdist group of a test whose fixtures (its own and theirs, by name) are `fixtures`: the first one marked
    `shared_work` (a session fixture that runs a grid; module fixtures may build on it), else the module of a
    module-scoped fixture (what a module builds once for its tests); None (no group) for a test that uses neither."""
    defs = [d[-1] for d in fixtures.values() if d]
    shared = [d.argname for d in defs if d.argname in SHARED_WORK]
    modules = [d.func.__module__ for d in defs if d.scope == "module"]
    return next(iter(shared + modules), None)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Every test of a `work_group` runs in one xdist worker (`--dist loadgroup`), so what the group shares is
    built once per session, not once per worker."""
    for item in items:
        group = work_group(item._fixtureinfo.name2fixturedefs) if hasattr(item, "_fixtureinfo") else None
        if group:
            item.add_marker(pytest.mark.xdist_group(group))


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
def smoke_data(medium_stitch):  # noqa: ANN001, ANN201
    """The real tiny pointmaze stitch dataset and its RD-HRL prepare (TRE tables), one for every RD-HRL test."""
    from algorithms import rdhrl
    from tests.rdhrl_toys import config

    return medium_stitch, rdhrl.prepare(medium_stitch, config("rdhrl"))


@pytest.fixture(scope="session")
@shared_work
def plugin_beside_hiql_and_rdhrl(tmp_path_factory: pytest.TempPathFactory, session_home: Path) -> Path:
    """One smoke grid on pointmaze-medium-navigate, one seed each of HIQL, the example PyTorch plugin
    (registered through HARNESS_PLUGINS) and two RD-HRL cells with the categorical TI head, one holding g^TI
    for 5 steps and one re-planning it every step: `harness report` finds the plugin's column in it,
    `harness rollouts` replays its RD-HRL checkpoints and `harness reevaluate` turns the first RD-HRL cell
    into the second (tests/test_reevaluate.py). One grid for all three keeps the default suite short."""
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
