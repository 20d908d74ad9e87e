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
