"""One formatter and one linter, enforced by the test command CI runs: `ruff format` and `ruff check`."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RUFF = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")


@pytest.mark.skipif(RUFF is None, reason="ruff is not installed (./setup.sh installs the dev tools)")
@pytest.mark.parametrize("command", [["format", "--check"], ["check"]])
def test_ruff(command: list[str]) -> None:
    proc = subprocess.run([RUFF, *command, "."], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-1000:]
