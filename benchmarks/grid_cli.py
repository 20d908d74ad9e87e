"""The `harness run` command lines the benchmark scripts time, in one place."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def smoke_grid_command(
    tasks: Sequence[str], algos: Sequence[str], seeds: int, out: Path, extra: Sequence[str] = ()
) -> list[str]:
    """`harness run` over pointmaze tasks x algos x seeds at the smoke budget, quiet, into `out`."""
    return [
        sys.executable,
        "-m",
        "harness.cli",
        "run",
        "--suite",
        "pointmaze",
        "--tasks",
        ",".join(tasks),
        "--algos",
        ",".join(algos),
        "--seeds",
        str(seeds),
        "--profile",
        "smoke",
        "--out",
        str(out),
        "--quiet",
        *extra,
    ]


def run_timed(cmd: Sequence[str], what: str, env: Mapping[str, str] | None = None) -> tuple[float, str]:
    """Run `cmd` from the repository root; its wall seconds and the first line of its stderr.
    A failure ends the benchmark with its stderr's tail."""
    start = time.perf_counter()
    proc = subprocess.run(list(cmd), cwd=ROOT, capture_output=True, text=True, env=env)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{what} failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    return elapsed, (proc.stderr.splitlines() or [""])[0]
