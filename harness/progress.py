"""Live view of a grid: cells done / running / failed / left, step and last score of running cells, and the
remaining time by the cost model (`harness.cost.Plan.remaining_s`, at rates updated from the run's rows)."""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence

from rich.console import Console
from rich.live import Live
from rich.table import Table

from harness.cost import Plan, hours
from harness.results import Cell, ResultsStore, read_marker, read_row

REESTIMATE_S = 30.0  # the remaining time is re-estimated (reading the run's rows) at most this often


class GridProgress:
    def __init__(
        self, store: ResultsStore, cells: Sequence[Cell], quiet: bool = False, plan: Plan | None = None
    ) -> None:
        self.store, self.cells, self.plan = store, list(cells), plan
        self.estimated: tuple[float, str] = (-REESTIMATE_S, "-")  # (when, remaining time)
        self.console = Console(stderr=True)
        self.live = Live(console=self.console, refresh_per_second=2) if sys.stderr.isatty() and not quiet else None
        self.quiet = quiet
        self.reported: set[str] = set()
        if self.live is not None:
            self.live.start()

    def _last(self, cell: Cell) -> tuple[int, float | None]:
        steps = sorted(self.store.written_steps(cell))
        if not steps:
            return 0, None
        row = read_row(self.store.row_path(cell, steps[-1]))
        return steps[-1], row["score"]

    def _counts(self, running: Sequence[Cell]) -> dict[str, int]:
        done = sum(self.store.is_done(c) for c in self.cells)
        failed = sum((self.store.root / "failed" / f"{c.cell_id}.json").exists() for c in self.cells)
        return {"done": done, "running": len(running), "failed": failed, "left": len(self.cells) - done - len(running)}

    def _left(self) -> str:
        """About how long the grid has left ("-" without a plan), re-estimated every REESTIMATE_S."""
        if self.plan is None:
            return "-"
        if time.time() - self.estimated[0] >= REESTIMATE_S:
            done = [c.cell_id for c in self.cells if self.store.is_done(c)]
            self.estimated = (time.time(), hours(self.plan.remaining_s(self.store.root, done)))
        return self.estimated[1]

    def refresh(self, running: Sequence[Cell]) -> None:
        counts = self._counts(running)
        if self.live is not None:
            title = " | ".join(f"{k} {v}" for k, v in counts.items())
            table = Table(title=f"{title} | about {self._left()} left")
            for col in ("cell", "step", "last score"):
                table.add_column(col)
            for c in running:
                step, score = self._last(c)
                table.add_row(c.cell_id, str(step), "-" if score is None else f"{score:.1f}")
            self.live.update(table)
        elif not self.quiet:
            for c in self.cells:
                if c.cell_id not in self.reported and self.store.is_done(c):
                    self.reported.add(c.cell_id)
                    step, score = self._last(c)
                    self.console.print(
                        f"done {c.cell_id}: step {step} score {score:.1f} "
                        f"({counts['done']}/{len(self.cells)} done, {counts['failed']} failed; "
                        f"about {self._left()} left)"
                    )

    def finish(self) -> None:
        self.refresh([])
        if self.live is not None:
            self.live.stop()
        for c in self.cells:  # each failure's reason, in one line (its traceback is in logs/<cell_id>.log)
            failed = self.store.root / "failed" / f"{c.cell_id}.json"
            if failed.exists() and not self.store.is_done(c):
                reason = read_marker(failed).get("reason", "no reason recorded")
                self.console.print(f"failed {c.cell_id}: {reason}", soft_wrap=True, markup=False, highlight=False)
        counts = self._counts([])
        self.console.print(
            f"grid: {counts['done']}/{len(self.cells)} cells done, {counts['failed']} failed; "
            f"results in {self.store.root}"
        )
