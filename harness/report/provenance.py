"""What made the numbers: each run dir's command, git revision, versions, machine and data; and the
refusal to pool, in one column, cells of a task that were trained on different data."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from harness.environment import made_with_text
from harness.errors import HarnessError
from harness.report.columns import column_key
from harness.results import RunSource, data_hashes, manifest_records, run_source

SHORT = 12  # hex digits of a digest shown in a provenance line


def provenance(dirs: Sequence[Path | str | RunSource]) -> list[str]:
    """What made the numbers: each run dir's command, git revision, key versions, machine and data."""
    lines = []
    for source in map(run_source, dirs):
        records = manifest_records(source.path)
        lines += [_provenance_line(source, m, resumed=i > 0) for i, m in enumerate(records)]
    return lines


def _short(digest: str) -> str:
    return digest.partition(":")[2][:SHORT] or digest


def _packages(lock: Mapping[str, Any]) -> str:
    """'; the locked package set' / '; 3 packages differ from requirements.lock (jax ...)'; '' where not compared."""
    if lock.get("locked") is None:
        return ""
    if lock["locked"]:
        return f"; the locked package set ({lock['file']})"
    first = lock.get("differs", ["?"])[0]
    return f"; {lock.get('n_differs', '?')} packages differ from {lock['file']} ({first}, ...)"


def _data(m: Mapping[str, Any]) -> str:
    """'; data: TASK <hash> (FILE <hash>, made under ...), ...' for the tasks whose cells this record trained (the
    files the suite made them with, and the numerical code paths where the harness generated them); '' where none."""
    by_task: dict[str, dict[str, Any]] = {}
    for entry in m.get("cells", {}).values():
        if entry.get("data"):
            by_task.setdefault(entry.get("cell", {}).get("task", "?"), entry["data"])
    parts = []
    for task, data in sorted(by_task.items()):
        made = made_with_text(data.get("made_with", {}))
        inputs = ", ".join(
            [f"{name} {_short(d)}" for name, d in sorted(data.get("inputs", {}).items())]
            + ([f"made under {made}"] if made else [])
        )
        parts.append(f"{task} {_short(data.get('arrays', '?'))}" + (f" ({inputs})" if inputs else ""))
    return f"; data: {', '.join(parts)}" if parts else ""


def _provenance_line(d: RunSource, m: dict[str, Any], resumed: bool) -> str:
    versions = ", ".join(
        f"{k} {v}"
        for k, v in m.get("versions", {}).items()
        if k in ("rdhrl-harness", "jax", "flax", "mujoco", "ogbench", "ray")
    )
    machine = m.get("machine", {})
    return (
        f"{'Resumed' if resumed else 'Run'} {d}: `{_relative(m.get('command', '?'))}` at git "
        f"{m.get('git_revision', '?')}, started {m.get('started', '?')}; {versions}; "
        f"{machine.get('platform', '?')}, {machine.get('cpus', '?')} CPUs{_code_paths(machine)}"
        f"{_packages(m.get('lock', {}))}{_data(m)}."
    )


def _relative(command: str) -> str:
    """`command` with the working directory's absolute paths made relative to it (a run started with
    `--out /home/me/repo/runs/x` reads `--out runs/x` from the repository), so no table names one machine's paths."""
    return command.replace(f"{Path.cwd()}/", "")


def _code_paths(machine: Mapping[str, Any]) -> str:
    """' (numpy_simd ..., openblas ..., XLA_FLAGS ...)': the numerical code paths a run's cells ran; '' for a
    record from before they were recorded."""
    if "numerics" not in machine:
        return ""
    flags = f", XLA_FLAGS {machine['xla_flags']}" if machine.get("xla_flags") else ""
    return f" ({made_with_text(machine['numerics'])}{flags})"


def data_by_cell(dirs: Sequence[Path | str | RunSource]) -> dict[tuple[str, str], set[str]]:
    """(run dir as the rows name it, cell id) -> the dataset hashes its manifests record (empty: unknown)."""
    return {
        (str(source.path), cell_id): hashes
        for source in map(run_source, dirs)
        for cell_id, hashes in data_hashes(manifest_records(source.path)).items()
    }


def check_same_data(rows: pd.DataFrame, data: Mapping[tuple[str, str], set[str]]) -> None:
    """Raise HarnessError (one line) where one (task, column) holds cells trained on different data (different
    dataset hashes); cells without a recorded hash (runs made before fingerprints) are unknown, never refused."""
    cells = rows[["run_dir", "cell_id", "task", "algo", "overrides"]].drop_duplicates()
    for (task, algo, overrides), group in cells.groupby(["task", "algo", "overrides"], sort=True):
        where: dict[str, list[str]] = {}
        for run_dir, cell_id in zip(group["run_dir"], group["cell_id"]):
            for digest in data.get((run_dir, cell_id), set()):
                where.setdefault(digest, []).append(run_dir)
        if len(where) > 1:
            seen = "; ".join(
                f"{_short(h)} ({len(dirs)} cells, {', '.join(sorted(set(dirs)))})" for h, dirs in sorted(where.items())
            )
            raise HarnessError(
                f"{task}, column {column_key(algo, overrides)}: its cells were trained on different data "
                f"(dataset {seen}); report them apart (DIR:ALGO,ALGO or --tasks selects) or pass "
                "--allow-mixed-data to pool them"
            )
