"""Which numerical code paths a generated episode's bits depend on: the same episodes of a task, made in a fresh
interpreter under each OpenBLAS kernel (`OPENBLAS_CORETYPE`) and numpy SIMD setting (`NPY_DISABLE_CPU_FEATURES`).

  python benchmarks/generation_numerics.py [--task puzzle-3x3-play] [--episodes 2]

Prints one line per setting: the blake2b of the episodes' arrays, their last observation's first floats, and
what `suites.generation.numerics` records under it. A setting this CPU cannot run (a kernel it lacks) prints
its exit status instead. The settings change only the child processes' environment (never the tests' or CI's).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SETTINGS = {  # name: environment changes (None: unset)
    "as set here": {},
    "OpenBLAS autodetected": {"OPENBLAS_CORETYPE": None, "OPENBLAS_L2_SIZE": None},
    "OpenBLAS Haswell": {"OPENBLAS_CORETYPE": "Haswell"},
    "OpenBLAS SkylakeX": {"OPENBLAS_CORETYPE": "SkylakeX"},
    "OpenBLAS Haswell, numpy without X86_V4": {
        "OPENBLAS_CORETYPE": "Haswell",
        "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL",
    },
    "OpenBLAS SkylakeX, numpy without X86_V4": {
        "OPENBLAS_CORETYPE": "SkylakeX",
        "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL",
    },
    "OpenBLAS SkylakeX, numpy without AVX512_ICL": {
        "OPENBLAS_CORETYPE": "SkylakeX",
        "NPY_DISABLE_CPU_FEATURES": "AVX512_ICL",
    },
}


def child(task: str, episodes: int) -> None:
    """In the child: make episodes 0 .. episodes-1 of `task` with the suite's own worker; print one JSON line."""
    import numpy as np

    from suites import generation, manipspace

    _, _, steps = manipspace.dataset_size(task, "cpu")
    out = manipspace._generate_episodes((task, 0, list(range(episodes)), steps))
    h = hashlib.blake2b(digest_size=8)
    for k in sorted(out):
        h.update(np.ascontiguousarray(out[k]).tobytes())
    last = [round(float(x), 7) for x in out["observations"][-1][:3]]
    print(json.dumps({"hash": h.hexdigest(), "last": last, "numerics": generation.numerics()}))


def run(task: str, episodes: int, changes: dict[str, str | None]) -> str:
    env = {k: v for k, v in os.environ.items() if k not in changes} | {k: v for k, v in changes.items() if v}
    cmd = [sys.executable, __file__, "--child", "--task", task, "--episodes", str(episodes)]
    done = subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True)
    if done.returncode:
        return f"exit {done.returncode}: this CPU cannot run it"
    r = json.loads(done.stdout.strip().splitlines()[-1])
    made = ", ".join(f"{k} {v}" for k, v in sorted(r["numerics"].items()))
    return f"{r['hash']}  last obs {r['last']}  ({made})"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="puzzle-3x3-play")
    p.add_argument("--episodes", type=int, default=2)
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child:
        return child(args.task, args.episodes)
    print(f"{args.task}, episodes 0-{args.episodes - 1} (cpu profile's length), data seed 0")
    for name, changes in SETTINGS.items():
        print(f"- {name}: {run(args.task, args.episodes, changes)}", flush=True)


if __name__ == "__main__":
    main()
