"""What test modules share: the harness CLI in a subprocess (`harness`), the smoke budget its grids run at
(`SMOKE`), the repository root, and the mark of a fixture that does a grid's (or a dataset's) work once."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

ROOT = Path(__file__).resolve().parent.parent
SMOKE = [
    "--suite",
    "pointmaze",
    "--profile",
    "smoke",
    "--steps",
    "200",
    "--eval-every",
    "100",
    "--eval-episodes",
    "1",
    "--quiet",
]
# The names of the fixtures marked `shared_work`; tests/conftest.py groups their tests.
SHARED_WORK: set[str] = set()

F = TypeVar("F", bound=Callable)


def harness(*args: str, env: dict | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    """`harness ARGS` from the repository root, in this venv, with `env` over this process's environment."""
    return subprocess.run(
        [sys.executable, "-m", "harness.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
        cwd=ROOT,
    )


def shared_work(fixture: F) -> F:
    """Marks a module- or session-scoped fixture that trains a grid or makes data: every test that uses it, directly
    or through another fixture, runs in one xdist worker (`--dist loadgroup`, tests/conftest.py), so the work is
    done once per session, not once per worker. Goes under `@pytest.fixture`."""
    SHARED_WORK.add(fixture.__name__)
    return fixture
