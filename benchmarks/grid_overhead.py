"""What a grid cell pays besides training and evaluation (issue 13): a smoke grid of 12 cells, timed.

In a fresh $HARNESS_HOME, the smoke datasets are generated first (timed on their own), then the same
grid runs twice into new run directories: cold (empty persistent XLA cache) and warm (the cache the
first run filled). Each row records where its cell's time went (`time/setup_s`, `time/train_s`,
`time/eval_s`, `time/save_s`: harness/cell.py); the rest of the grid's wall time is Ray's start, the
driver's planning and data loading, worker start-up and the gaps between cells.

    .venv/bin/python benchmarks/grid_overhead.py [--tasks A,B] [--algos X,Y] [--seeds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run as a script: the repository root
from benchmarks.grid_cli import run_timed, smoke_grid_command  # noqa: E402

PHASES = ("setup", "train", "eval", "save")


def final_rows(run_dir: Path) -> list[dict]:
    """Each cell's last row (its figures cover the whole cell)."""
    rows = []
    for cell_dir in sorted((run_dir / "rows").iterdir()):
        steps = [json.loads(p.read_text()) for p in cell_dir.glob("*.json")]
        rows.append(max(steps, key=lambda r: r["step"]))
    return rows


def summary(label: str, wall: float, rows: list[dict], slots: int) -> str:
    """One Markdown row: grid wall, seconds per cell, mean in-cell seconds per phase, share training."""
    n = len(rows)
    phase = {p: sum(r[f"time/{p}_s"] for r in rows) / n for p in PHASES}
    in_cell = sum(r["wall_time_s"] for r in rows) / n
    busy = wall * slots
    cells = " | ".join(f"{phase[p]:.1f}" for p in PHASES)
    return (
        f"| {label} | {n} | {wall:.0f} | {busy / n:.1f} | {in_cell:.1f} | {cells} | "
        f"{100 * phase['train'] * n / busy:.0f} % | {100 * (busy - in_cell * n) / busy:.0f} % |"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", default="pointmaze-medium-navigate,pointmaze-medium-stitch")
    p.add_argument("--algos", default="gcbc,hiql")
    p.add_argument("--seeds", type=int, default=3)
    args = p.parse_args()
    tasks, algos = args.tasks.split(","), args.algos.split(",")
    slots = os.cpu_count() or 1  # --cpus 1 per cell (the default): one cell per core
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "HARNESS_HOME": str(Path(tmp) / "home")}
        data_s = 0.0
        for task in tasks:
            cmd = [sys.executable, "-m", "harness.cli", "data", "generate", task, "--profile", "smoke"]
            data_s += run_timed(cmd, f"generating {task}", env)[0]
        lines = []
        for label in ("cold XLA cache", "warm XLA cache"):
            out = Path(tmp) / label.split()[0]
            wall, first = run_timed(smoke_grid_command(tasks, algos, args.seeds, out), "the grid", env)
            lines.append(summary(label, wall, final_rows(out), slots))
    print(f"smoke grid: {', '.join(tasks)} x {', '.join(algos)} x {args.seeds} seeds; {slots} cells at a time")
    print(f"its first line: {first}")
    print(f"smoke data generated first: {data_s:.0f} s (not in the grid's wall time)\n")
    head = ["run", "cells", "grid wall s", "s per cell", "in-cell s"] + [f"{p} s" for p in PHASES]
    print("| " + " | ".join(head + ["training share", "outside cells"]) + " |")
    print("|" + "---|" * (len(head) + 2))
    print("\n".join(lines))
    print(
        "\ns per cell = grid wall x cells at a time / cells; the phases are means per cell; training share = "
        "all cells' train seconds / (grid wall x cells at a time); outside cells = the rest of that busy time "
        "not inside any cell's run (Ray start, driver, worker start-up, idle cores)."
    )


if __name__ == "__main__":
    main()
