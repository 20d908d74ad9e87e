"""What a grid costs before it runs: a cost model of rates measured on this machine.

A cell's seconds are

    setup + updates × (seconds per update) + evaluations × episodes per task × (seconds per episode round)

with three measured rates: seconds per update per (suite, algorithm) at the reference network size
(scaled to the cell's batch and widths by `size_factor`), seconds per evaluation round (one episode of
each evaluation task) per (suite, task, algorithm), and setup seconds per (suite, algorithm). A variant
without rates of its own (rdhrl-tre) takes its family's (rdhrl); an algorithm or task without any, the
median of its task's or suite's. The rates shipped in
`cost_rates.json` are medians over the committed rows of `reports/runs/*` (one-CPU cells, two at a time
on the 2-core machine), written by `benchmarks/cost_model.py fit`; its `check` measures the model against
each committed cell's own cost. A running grid replaces them with its own rows' rates as they come
(`Rates.updated`), so the progress line's remaining time sharpens as the grid goes.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

from harness.paths import object_problem, read_json

if TYPE_CHECKING:
    from harness.cell import Budget
    from harness.results import Cell

RATES_PATH = Path(__file__).with_name("cost_rates.json")
REFERENCE_SIZE = 128 * 2 * 256 * 256  # the cpu profile's: batch 128, value and actor nets 2×256
# Time per update grows as (batch × hidden weights)^0.85, not linearly: bigger matrices run nearer the
# device's peak. From reports/benchmarks.md ("Cost model"): 15× the cpu profile's size (batch 256, 3×512)
# took 9.9× its time per update (138.7 against 14.0 updates/s); log 9.9 / log 15 = 0.85.
SIZE_EXPONENT = 0.85
BEYOND_ONE_MACHINE_H = 24.0  # a grid longer than this on one machine is a cluster's job


def family(algo: str) -> str:
    """The algorithm a variant belongs to (rdhrl-tre -> rdhrl): its rates stand in for a variant's own."""
    return algo.split("-")[0]


def _mlp_weights(hidden: Sequence[int]) -> int:
    return sum(a * b for a, b in zip(hidden, hidden[1:])) or (hidden[0] if hidden else 0)


def size_factor(config: Any) -> float:
    """A config's cost per update relative to the reference size: (batch × hidden weights of its value
    and actor nets)^SIZE_EXPONENT over the reference's. Configs without those fields count as the reference."""
    batch = getattr(config, "batch_size", None)
    nets = [getattr(config, name, None) for name in ("value_hidden_dims", "actor_hidden_dims")]
    nets = [tuple(n) for n in nets if n]
    if batch is None or not nets:
        return 1.0
    return (batch * sum(_mlp_weights(n) for n in nets) / REFERENCE_SIZE) ** SIZE_EXPONENT


def _lookup(table: Mapping[str, float], keys: Sequence[str], anywhere: str | None = None) -> float:
    """The first of `keys` in `table`; else the median of the entries ending in `anywhere` (an algorithm's
    rates in other suites); else of the entries that share the longest leading part ("suite/task/", then
    "suite/") with the first key; else of all."""
    for key in keys:
        if key in table:
            return table[key]
    elsewhere = [v for k, v in table.items() if anywhere and k.endswith(anywhere)]
    if elsewhere:
        return statistics.median(elsewhere)
    parts = keys[0].split("/")
    for n in range(len(parts) - 1, 0, -1):
        found = [v for k, v in table.items() if k.startswith("/".join(parts[:n]) + "/")]
        if found:
            return statistics.median(found)
    if not table:
        raise ValueError("empty cost rates table")
    return statistics.median(table.values())


@dataclass(frozen=True)
class CellCost:
    setup_s: float
    train_s: float
    eval_s: float

    @property
    def total_s(self) -> float:
        return self.setup_s + self.train_s + self.eval_s


@dataclass(frozen=True)
class Rates:
    """Measured rates (see the module docstring); `source` says where they come from."""

    update_s: dict[str, float]  # "suite/algo" -> seconds per update at REFERENCE_SIZE
    round_s: dict[str, float]  # "suite/task/algo" -> seconds per evaluation round (one episode of each eval task)
    setup_s: dict[str, float]  # "suite/algo" -> seconds from the cell's start to its first update
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    def cell_cost(
        self, suite: str, task: str, algo: str, size: float, steps: int, evals: int, episodes: int
    ) -> CellCost:
        """The predicted cost of a cell of `size` (`size_factor` of its config) and budget."""
        return CellCost(
            setup_s=_lookup(self.setup_s, [f"{suite}/{algo}", f"{suite}/{family(algo)}"], f"/{algo}"),
            train_s=steps * _lookup(self.update_s, [f"{suite}/{algo}", f"{suite}/{family(algo)}"], f"/{algo}") * size,
            eval_s=evals
            * episodes
            * _lookup(self.round_s, [f"{suite}/{task}/{algo}", f"{suite}/{task}/{family(algo)}"]),
        )

    def updated(self, measured: Rates) -> Rates:
        """These rates with `measured`'s (e.g. a running grid's own rows) in place of theirs."""
        return Rates(
            update_s={**self.update_s, **measured.update_s},
            round_s={**self.round_s, **measured.round_s},
            setup_s={**self.setup_s, **measured.setup_s},
            source=f"{self.source}, updated from {measured.source}" if measured.source else self.source,
            meta=self.meta,
        )

    def to_json(self) -> dict[str, Any]:
        return {"update_s": self.update_s, "round_s": self.round_s, "setup_s": self.setup_s, "meta": self.meta}


RATE_KEYS = ("update_s", "round_s", "setup_s", "meta")


def load_rates(path: Path = RATES_PATH) -> Rates:
    """The cost model's rates in `path` (the shipped `cost_rates.json`); a damaged file is one line."""
    fix = "restore it (`git checkout harness/cost_rates.json`, or reinstall the harness)"
    payload = read_json(path, "cost rates", fix, lambda p: object_problem(p, RATE_KEYS))
    return Rates(payload["update_s"], payload["round_s"], payload["setup_s"], source=path.name, meta=payload["meta"])


@dataclass(frozen=True)
class Measurement:
    """One cell's cost as its latest row records it (`harness.results.Row` timings)."""

    cell_id: str
    suite: str
    task: str
    algo: str
    step: int
    setup_s: float
    train_s: float
    eval_s: float
    evals: int  # evaluations done by `step`
    episodes: int  # episodes per evaluation task
    size: float  # size_factor of its config
    wall_s: float  # the row's wall time (start to this row, over resumes)


def fit_rates(measured: Iterable[Measurement], source: str = "") -> Rates:
    """Medians of each key's per-cell rates (a cell whose part took no time gives that part no rate)."""
    update: dict[str, list[float]] = {}
    rounds: dict[str, list[float]] = {}
    setup: dict[str, list[float]] = {}
    for m in measured:
        if m.step > 0 and m.train_s > 0:
            update.setdefault(f"{m.suite}/{m.algo}", []).append(m.train_s / m.step / m.size)
        if m.evals > 0 and m.eval_s > 0:
            rounds.setdefault(f"{m.suite}/{m.task}/{m.algo}", []).append(m.eval_s / (m.evals * m.episodes))
        setup.setdefault(f"{m.suite}/{m.algo}", []).append(m.setup_s)
    med = lambda table: {k: statistics.median(v) for k, v in sorted(table.items())}  # noqa: E731
    return Rates(med(update), med(rounds), med(setup), source=source)


def run_measurements(root: Path) -> list[Measurement]:
    """Each cell's latest row in run dir `root`, with its budget and config from the run's manifests."""
    from harness.results import manifest_records, read_row

    cells: dict[str, Any] = {}
    for record in manifest_records(root):
        cells.update(record.get("cells", {}))
    out = []
    for cell_dir in sorted((root / "rows").glob("*")):
        rows = sorted(cell_dir.glob("*.json"))
        entry = cells.get(cell_dir.name)
        if not rows or entry is None or "budget" not in entry:
            continue
        row = read_row(rows[-1])
        if "time/train_s" not in row:
            continue
        config = SimpleNamespace(**entry.get("config", {}))  # a manifest's config read as attributes
        out.append(
            Measurement(
                cell_id=cell_dir.name,
                suite=row["suite"],
                task=row["task"],
                algo=row["algo"],
                step=row["step"],
                setup_s=row.get("time/setup_s", 0.0),
                train_s=row["time/train_s"],
                eval_s=row.get("time/eval_s", 0.0),
                evals=len(rows),
                episodes=entry["budget"]["eval_episodes"],
                size=size_factor(config),
                wall_s=row.get("wall_time_s", 0.0),
            )
        )
    return out


@dataclass(frozen=True)
class GridEstimate:
    cells: int
    cell_s: float  # sum over cells (one CPU each for cpus=1)
    slots: int  # cells at a time
    wall_s: float
    per_cell: dict[str, float]


def estimate(costs: Mapping[str, CellCost], slots: int) -> GridEstimate:
    """Wall time when `slots` cells run at a time: the longest-first greedy schedule of the cells' costs."""
    per_cell = {k: c.total_s for k, c in costs.items()}
    slots = max(1, min(slots, len(per_cell)))  # no more at a time than there are cells
    lanes = [0.0] * slots
    for seconds in sorted(per_cell.values(), reverse=True):
        lanes[lanes.index(min(lanes))] += seconds
    return GridEstimate(len(per_cell), sum(per_cell.values()), slots, max(lanes) if per_cell else 0.0, per_cell)


def hours(seconds: float) -> str:
    if seconds < 300:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    if seconds < 72 * 3600:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.0f} days"


def estimate_lines(est: GridEstimate, rates: Rates, where: str, gpus: float) -> list[str]:
    """The price of a grid, first thing: cells, parallelism, cell time and wall time; a grid beyond one
    machine says so and says where to take it."""
    lines = [
        f"estimate: {est.cells} cell{'' if est.cells == 1 else 's'} to run, {est.slots} at a time {where}: "
        f"about {hours(est.wall_s)} "
        f"({hours(est.cell_s)} of cell time; rates: {rates.source})"
    ]
    if gpus > 0:
        lines.append("estimate: the rates are this CPU's (no GPU calibration yet); on a GPU expect less")
    if est.wall_s > BEYOND_ONE_MACHINE_H * 3600:
        lines.append(
            f"estimate: beyond one machine (over {BEYOND_ONE_MACHINE_H:.0f} h here): run it on a Ray cluster "
            "(--address; README 'Run on a Ray cluster'), or on GPUs with seed groups (--gpus 1 --seed-group K "
            "trains K seeds of a cell in one vmapped program)"
        )
    return lines


def slots_for(per_cell: Mapping[str, float], total: Mapping[str, float]) -> int:
    """Cells at a time where `total` holds every resource a cell asks for (`per_cell`, Ray's names: CPU,
    GPU, memory in bytes), at least one; a resource asked for none of, or that `total` does not know, sets no limit."""
    fits = [math.floor(total[k] / v) for k, v in per_cell.items() if v > 0 and total.get(k)]
    return max(1, min(fits, default=1))


@dataclass(frozen=True)
class Plan:
    """The cells a grid will run, their budgets and sizes (`size_factor` of each config, by cell id),
    the rates to price them at, and how many run at a time where."""

    cells: Sequence[Cell]
    budgets: Mapping[str, Budget]
    sizes: Mapping[str, float]
    rates: Rates
    slots: int
    where: str

    def costs(self, rates: Rates | None = None) -> dict[str, CellCost]:
        """Each cell's predicted cost at `rates` (the plan's own by default)."""
        rates = rates or self.rates
        out = {}
        for c in self.cells:
            b = self.budgets[c.cell_id]
            out[c.cell_id] = rates.cell_cost(
                c.suite, c.task, c.algo, self.sizes[c.cell_id], b.train_steps, len(b.eval_steps()), b.eval_episodes
            )
        return out

    def lines(self, gpus: float, root: Path | None = None) -> list[str]:
        """The price (`estimate_lines`); with run dir `root`, of what is left there (`left`)."""
        costs = self.left(root) if root is not None else self.costs()
        return estimate_lines(estimate(costs, self.slots), self.rates, self.where, gpus)

    def left(self, root: Path, done: Iterable[str] = ()) -> dict[str, CellCost]:
        """The cost left of each cell not in `done`: its predicted cost at rates updated from run dir
        `root`'s own rows, less the wall time its rows say it has spent."""
        measured = run_measurements(root)
        rates = self.rates.updated(fit_rates(measured, source="this run's rows")) if measured else self.rates
        spent = {m.cell_id: m.wall_s for m in measured}
        finished = set(done)
        return {
            k: CellCost(0.0, max(0.0, cost.total_s - spent.get(k, 0.0)), 0.0)
            for k, cost in self.costs(rates).items()
            if k not in finished
        }

    def remaining_s(self, root: Path, done: Iterable[str]) -> float:
        """Wall seconds left in run dir `root` (`left`, scheduled on the plan's slots)."""
        return estimate(self.left(root, done), self.slots).wall_s
