"""Append-only results store of one run directory.

Layout of a run directory `DIR`:

    DIR/manifest.json                    command, resolved configs, versions (locked set?), git revision, machine,
                                         each cell's data fingerprint (`cells.<id>.data`); a resume appends its
                                         own record to DIR/manifest-resumes.jsonl
    DIR/driver.json                      the `harness run` holding DIR while it runs (`harness.hold`)
    DIR/rows/<cell_id>/<step:010d>.json  one evaluation row, written once, atomically (temp + rename)
    DIR/done/<cell_id>.json              written last, atomically: the cell is finished
    DIR/failed/<cell_id>.json            the cell failed: reason, step, attempt (traceback in logs/)
    DIR/logs/<cell_id>.log               the cell's log and tracebacks
    DIR/checkpoints/<cell_id>.pkl        the cell's latest training checkpoint (for resume)
    DIR/checkpoints/<cell_id>/step-S.pkl the checkpoint at each evaluation step S (rollouts; resume)

Rows are never rewritten: a resumed cell only adds rows for steps it has not written yet. Readers
(`load_results`) see one row per (cell, evaluation step). A seed group (`harness.cell.run_group`)
writes each of its cells' files exactly as that cell alone would.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from harness.errors import HarnessError
from harness.paths import atomic_path, damaged, object_problem, read_json, reading_problem

ROW_COLUMNS = ("cell_id", "suite", "task", "algo", "overrides", "seed", "profile", "step", "score", "final")
ROW_KEYS = ("task", "algo", "step", "score")  # what every reader of a row reads


def row_problem(row: Any) -> str | None:
    """What keeps `row` from being an evaluation row (`Row.to_json`): not an object, a key missing, a score or
    step that is not a number; or None."""
    problem = object_problem(row, ROW_KEYS)
    if problem:
        return problem
    if isinstance(row["score"], bool) or not isinstance(row["score"], (int, float)):
        return f"its score is {row['score']!r}, not a number"
    return None if isinstance(row["step"], int) else f"its step is {row['step']!r}, not an integer"


def cell_fix(root: Path, cell_id: str, what: str) -> str:
    """What to do about a damaged file of a finished or started cell whose rows cannot be made again alone:
    train the cell again from the start (its files removed), or set the run dir aside."""
    files = f"rows/{cell_id}/, checkpoints/{cell_id}/, checkpoints/{cell_id}.pkl and done/{cell_id}.json"
    return f"remove {files} from {root} and re-run the same command to {what}, or move the run dir aside"


MARKER_FIXES = {  # what to do about a damaged done/failed marker, by its folder
    "done": "remove it and re-run the same command: the cell resumes from its checkpoints, its rows kept",
    "failed": "remove it and re-run the same command to retry that cell",
}


def read_marker(path: Path) -> dict[str, Any]:
    """A done or failed marker (DIR/done/<cell_id>.json, DIR/failed/...), checked: an object with its `cell`."""
    fix = MARKER_FIXES[Path(path).parent.name]
    return read_json(path, f"{Path(path).parent.name} marker", fix, lambda p: object_problem(p, ["cell"]))


def read_row(path: Path) -> dict[str, Any]:
    """The row at `path` (rows/<cell_id>/<step>.json), checked (`row_problem`); a damaged one is one line."""
    path = Path(path)
    fix = cell_fix(path.parent.parent.parent, path.parent.name, "train that cell again")
    return read_json(path, "row", fix, row_problem)


@dataclass(frozen=True)
class Cell:
    """One (task, algorithm variant, config overrides, seed) of a grid."""

    suite: str
    task: str
    algo: str
    seed: int
    profile: str
    overrides: tuple[tuple[str, Any], ...] = ()

    @property
    def overrides_str(self) -> str:
        return ",".join(f"{k}={v}" for k, v in self.overrides)

    @property
    def cell_id(self) -> str:
        extra = "" if not self.overrides else "__" + self.overrides_str.replace("/", "_").replace("=", "-")
        return f"{self.task}__{self.algo}{extra}__seed{self.seed}"


@dataclass(frozen=True)
class Row:
    """One evaluation of one cell at one training step."""

    cell: Cell
    step: int
    score: float
    final: bool
    per_task: dict[str, float] = field(default_factory=dict)  # eval-task name -> score
    metrics: dict[str, float] = field(default_factory=dict)  # training metrics at that step
    wall_time_s: float = 0.0
    timing: dict[str, float] = field(default_factory=dict)  # seconds so far, over resumes: setup, train, eval, save
    node: str = ""  # where it ran: hostname, plus "/<Ray node id>" in a Ray task (`harness.cell.node_name`)

    def to_json(self) -> dict[str, Any]:
        c = self.cell
        return {
            "cell_id": c.cell_id,
            "suite": c.suite,
            "task": c.task,
            "algo": c.algo,
            "overrides": c.overrides_str,
            "seed": c.seed,
            "profile": c.profile,
            "step": self.step,
            "score": self.score,
            "final": self.final,
            **{f"task/{k}": v for k, v in self.per_task.items()},
            **{f"metric/{k}": v for k, v in self.metrics.items()},
            "wall_time_s": self.wall_time_s,
            **{f"time/{k}_s": v for k, v in self.timing.items()},
            "node": self.node,
        }


def _write_json(path: Path, payload: dict[str, Any]) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(payload, sort_keys=True, default=str) + "\n")


class ResultsStore:
    def __init__(self, root: Path) -> None:
        self.root = Path(root)

    def row_path(self, cell: Cell, step: int) -> Path:
        return self.root / "rows" / cell.cell_id / f"{step:010d}.json"

    def write_row(self, row: Row) -> None:
        """Append one row; a row that already exists is left untouched (resume never rewrites)."""
        path = self.row_path(row.cell, row.step)
        if not path.exists():
            _write_json(path, row.to_json())

    def row_times(self, cell: Cell, step: int) -> tuple[dict[str, float], float]:
        """The seconds per phase (`Row.timing`) and the wall seconds of a cell's row at `step`."""
        row = read_row(self.row_path(cell, step))
        phases = {k.removeprefix("time/").removesuffix("_s"): v for k, v in row.items() if k.startswith("time/")}
        return phases, row.get("wall_time_s", 0.0)

    def written_steps(self, cell: Cell) -> set[int]:
        d = self.root / "rows" / cell.cell_id
        return {int(p.stem) for p in d.glob("*.json")} if d.exists() else set()

    def check_files(self, cells: Sequence[Cell]) -> None:
        """Read every file of the run dir a re-run of `cells` builds on: the manifest records, and each cell's
        rows and done and failed markers (a finished cell's last row, the done marker's step, must be there); the
        first damaged one is one HarnessError line naming it (a re-run never writes beside a damaged file, nor
        silently past one)."""
        manifest_records(self.root)
        for cell in cells:
            for step in sorted(self.written_steps(cell)):
                read_row(self.row_path(cell, step))
            for marker in MARKER_FIXES:
                path = self.root / marker / f"{cell.cell_id}.json"
                last = read_marker(path).get("step") if path.exists() else None
                if marker == "done" and isinstance(last, int) and not self.row_path(cell, last).exists():
                    read_row(self.row_path(cell, last))  # the finished cell's last row is gone: one line naming it

    def mark_done(self, cell: Cell, info: dict[str, Any]) -> None:
        _write_json(self.root / "done" / f"{cell.cell_id}.json", {"cell": asdict(cell), **info})
        failed = self.root / "failed" / f"{cell.cell_id}.json"
        if failed.exists():
            failed.unlink()

    def is_done(self, cell: Cell) -> bool:
        return (self.root / "done" / f"{cell.cell_id}.json").exists()

    def mark_failed(self, cell: Cell, reason: str, info: dict[str, Any]) -> None:
        _write_json(self.root / "failed" / f"{cell.cell_id}.json", {"cell": asdict(cell), "reason": reason, **info})

    def log_path(self, cell: Cell) -> Path:
        path = self.root / "logs" / f"{cell.cell_id}.log"
        path.parent.mkdir(parents=True, exist_ok=True)
        return path

    def checkpoint_path(self, cell: Cell) -> Path:
        return self.root / "checkpoints" / f"{cell.cell_id}.pkl"

    def step_checkpoint_path(self, cell_id: str, step: int) -> Path:
        """The checkpoint kept at each evaluation step (for `harness rollouts --step`)."""
        return self.root / "checkpoints" / cell_id / f"step-{step}.pkl"

    def checkpoint_steps(self, cell_id: str) -> list[int]:
        d = self.root / "checkpoints" / cell_id
        return sorted(int(p.stem.split("-")[1]) for p in d.glob("step-*.pkl")) if d.exists() else []

    def write_manifest(self, manifest: dict[str, Any]) -> None:
        """The first run writes manifest.json; a resume appends its own to manifest-resumes.jsonl."""
        path = self.root / "manifest.json"
        if not path.exists():
            _write_json(path, manifest)
        else:
            with open(self.root / "manifest-resumes.jsonl", "a") as f:
                f.write(json.dumps(manifest, sort_keys=True, default=str) + "\n")


def manifest_records(root: Path) -> list[dict[str, Any]]:
    """A run dir's manifest records, oldest first: manifest.json, then each resume's (manifest-resumes.jsonl)."""
    path, resumes = Path(root) / "manifest.json", Path(root) / "manifest-resumes.jsonl"
    fix = "restore it from a copy, or move the run dir aside and re-run the same command with a new --out"
    records = [read_json(path, "manifest", fix, record_problem)] if path.exists() else []
    lines = resumes.read_text().splitlines() if resumes.exists() else []
    for number, line in enumerate(lines, start=1):
        try:
            record = json.loads(line)
        except ValueError as exc:
            raise damaged(resumes, f"line {number} of", reading_problem(exc), RESUME_FIX) from exc
        problem = record_problem(record)
        if problem:
            raise damaged(resumes, f"line {number} of", problem, RESUME_FIX)
        records.append(record)
    return records


RESUME_FIX = "remove that line (one resume's record; the run's first is manifest.json) and re-run the same command"


def record_problem(record: Any) -> str | None:
    """What keeps a manifest record from being one (`harness.grid.manifest`): an object whose `cells`, where it
    has them, are an object of objects; or None."""
    if not isinstance(record, dict):
        return f"a JSON {type(record).__name__}, not an object"
    cells = record.get("cells", {})
    if not isinstance(cells, dict):
        return "its cells are not an object"
    bad = next((k for k, e in cells.items() if not isinstance(e, dict)), None)
    return None if bad is None else f"its entry of cell {bad} is not an object"


def recorded_cells(root: Path) -> dict[str, dict[str, Any]]:
    """cell id -> its latest manifest entry (cell, config, budget, data) over the run's records."""
    if not (Path(root) / "manifest.json").exists():
        raise HarnessError(f"{root} is not a run directory (no manifest.json)")
    entries: dict[str, dict[str, Any]] = {}
    for record in manifest_records(root):
        entries.update(record.get("cells", {}))
    return entries


def cell_of(entry: dict[str, Any]) -> Cell:
    """The Cell of a manifest entry (`recorded_cells`)."""
    raw = entry["cell"]
    return Cell(**{**raw, "overrides": tuple(tuple(kv) for kv in raw["overrides"])})


def data_entries(records: Sequence[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """cell id -> the data fingerprints (`harness.data.dataset.fingerprint`) its records hold, in record order
    (`cells.<id>.data`); a cell recorded before fingerprints were (or only by a resume that did not train it)
    has none: unknown."""
    entries: dict[str, list[dict[str, Any]]] = {}
    for record in records:
        for cell_id, entry in record.get("cells", {}).items():
            found = entry.get("data") or {}
            entries.setdefault(cell_id, []).extend([found] if found.get("arrays") else [])
    return entries


def data_hashes(records: Sequence[dict[str, Any]]) -> dict[str, set[str]]:
    """cell id -> the content hashes of the datasets its records say it trained on (`data_entries`)."""
    return {cell_id: {d["arrays"] for d in found} for cell_id, found in data_entries(records).items()}


def _read_rows(root: Path) -> Iterable[dict[str, Any]]:
    for path in sorted((root / "rows").glob("*/*.json")):
        row = read_row(path)
        row["run_dir"] = str(root)
        yield row


@dataclass(frozen=True)
class RunSource:
    """A run dir to read, and which algorithms' cells to take from it (None: all)."""

    path: Path
    algos: frozenset[str] | None = None

    def __str__(self) -> str:
        return f"{self.path}:{','.join(sorted(self.algos))}" if self.algos else str(self.path)

    def keeps(self, algo: str) -> bool:
        return self.algos is None or algo in self.algos


def run_source(arg: str | Path | RunSource) -> RunSource:
    """`DIR`, or `DIR:ALGO,ALGO` to take only those algorithms' cells from DIR (e.g. to leave out cells
    that another run dir reran at a newer default). A Path, or a string naming an existing path, is a
    plain DIR; so is any text whose part after the last ':' is not a list of algorithm names."""
    if isinstance(arg, RunSource):
        return arg
    if isinstance(arg, Path) or Path(arg).exists():
        return RunSource(Path(arg))
    path, _, algos = arg.rpartition(":")
    names = algos.split(",")
    if not path or not all(re.fullmatch(r"[A-Za-z0-9_-]+", n) for n in names):
        return RunSource(Path(arg))
    return RunSource(Path(path), frozenset(names))


def _check_run_dir(d: Path) -> None:
    if not (d / "rows").exists() and not (d / "manifest.json").exists():
        raise HarnessError(
            f"{d} is not a run directory (no manifest.json or rows/); pass a `harness run` --out directory"
        )


def _check_sources(sources: Sequence[RunSource]) -> None:
    """Every source a run dir, each given once (twice would count its rows twice)."""
    paths = [s.path.resolve() for s in sources]
    for source, path in zip(sources, paths):
        _check_run_dir(source.path)
        if paths.count(path) > 1:
            raise HarnessError(f"run dir {source.path} is given more than once; give it once (DIR:ALGO,ALGO selects)")


def _selected_rows(source: RunSource) -> list[dict[str, Any]]:
    """The source's rows of its selected algorithms; a selected algorithm without rows is an error."""
    rows = list(_read_rows(source.path))
    held = sorted({row["algo"] for row in rows})
    missing = sorted((source.algos or set()) - set(held))
    if missing:
        raise HarnessError(f"{source}: {source.path} has no {', '.join(missing)} cells (it has {', '.join(held)})")
    return [row for row in rows if source.keeps(row["algo"])]


def _check_one_source_per_cell(frame: pd.DataFrame) -> None:
    """A cell with rows in two run dirs would be scored from both (best-of-two, or pooled curves)."""
    dirs = frame.groupby("cell_id")["run_dir"].unique()
    shared = dirs[dirs.map(len) > 1]
    if len(shared):
        raise HarnessError(
            f"cell {shared.index[0]} has rows in {' and '.join(shared.iloc[0])} ({len(shared)} cells in more than one "
            "run dir); report one copy, e.g. DIR:ALGO,ALGO takes only those algorithms' cells from DIR"
        )


def load_results(dirs: Iterable[Path | str | RunSource]) -> pd.DataFrame:
    """All evaluation rows of one or more run directories (`run_source` arguments), one row per
    (cell, step); a cell may come from one run dir only."""
    sources = [run_source(d) for d in dirs]
    _check_sources(sources)
    rows = [row for s in sources for row in _selected_rows(s)]
    frame = pd.DataFrame(rows)
    if frame.empty:
        return pd.DataFrame(columns=[*ROW_COLUMNS, "run_dir"])
    _check_one_source_per_cell(frame)
    return frame


def load_failures(dirs: Iterable[Path | str | RunSource]) -> pd.DataFrame:
    """One row per failed cell: its identity, reason and the step it failed at. A failure counts
    wherever it is: a cell that failed in one dir and has rows in another is reported failed."""
    rows = []
    for source in map(run_source, dirs):
        for path in sorted((source.path / "failed").glob("*.json")):
            payload = read_marker(path)
            cell = payload.pop("cell")
            if source.algos is None or cell.get("algo") in source.algos:
                rows.append({**cell, **payload, "cell_id": path.stem, "run_dir": str(source.path)})
    return pd.DataFrame(rows)
