"""What made the numbers: each run dir's command, git revision, versions and machine."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from harness.results import RunSource, run_source


def provenance(dirs: Sequence[Path | str | RunSource]) -> list[str]:
    """What made the numbers: each run dir's command, git revision, key versions and machine."""
    lines = []
    for source in map(run_source, dirs):
        path, resumes = source.path / "manifest.json", source.path / "manifest-resumes.jsonl"
        if not path.exists():
            continue
        records = [json.loads(path.read_text())]
        records += [json.loads(line) for line in resumes.read_text().splitlines()] if resumes.exists() else []
        lines += [_provenance_line(source, m, resumed=i > 0) for i, m in enumerate(records)]
    return lines


def _provenance_line(d: RunSource, m: dict[str, Any], resumed: bool) -> str:
    versions = ", ".join(
        f"{k} {v}"
        for k, v in m.get("versions", {}).items()
        if k in ("rdhrl-harness", "jax", "flax", "mujoco", "ogbench", "ray")
    )
    machine = m.get("machine", {})
    return (
        f"{'Resumed' if resumed else 'Run'} {d}: `{m.get('command', '?')}` at git "
        f"{m.get('git_revision', '?')}, started {m.get('started', '?')}; {versions}; "
        f"{machine.get('platform', '?')}, {machine.get('cpus', '?')} CPUs."
    )
