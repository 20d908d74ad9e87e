"""The GPU check of issue 13 (run it through benchmarks/gpu_check.sh, which installs what it needs).

Measures HIQL and RD-HRL training updates/s at the paper configuration (batch 1024, 3x512 actor and
value) for 1 seed and for seed groups of 10 and 50 (benchmarks/train_throughput.py --seed-groups),
then the wall time of a 50-seed smoke-budget grid (`harness run ... --seeds 50 --gpus 1`, default
seed groups: every seed of a cell), and prints one table beside the paper's Table 9 (A40).
Each part runs in its own process, one after the other, so they never share the GPU's memory.
`--cpu`: the same steps at tiny sizes (smoke networks, groups of 1 and 2, a 2-seed grid), no GPU.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run as a script: the repository root
from benchmarks.grid_cli import ROOT, run_timed, smoke_grid_command  # noqa: E402

PAPER_TABLE_9 = {"hiql": 257.0, "rdhrl": 82.0}  # updates/s on an A40, one seed (Table 9)
NAMES = {"hiql": "HIQL", "rdhrl": "RD-HRL"}
TASK = "pointmaze-medium-navigate"


@dataclass(frozen=True)
class Sizes:
    profile: str
    overrides: tuple[str, ...]
    groups: tuple[int, ...]
    steps: int
    grid_seeds: int
    gpus: float


GPU = Sizes("paper", ("actor_hidden_dims=512x512x512", "value_hidden_dims=512x512x512"), (1, 10, 50), 200, 50, 1.0)
CPU = Sizes("smoke", (), (1, 2), 50, 2, 0.0)


def throughput(sizes: Sizes, out: Path) -> dict[str, dict[int, float]]:
    """Updates/s per seed, algorithm -> K -> rate (one process: benchmarks/train_throughput.py)."""
    cmd = [
        sys.executable,
        str(ROOT / "benchmarks" / "train_throughput.py"),
        "--algos",
        ",".join(PAPER_TABLE_9),
        "--profiles",
        sizes.profile,
        "--steps",
        str(sizes.steps),
        "--seed-groups",
        ",".join(map(str, sizes.groups)),
        "--json",
        str(out),
        *[a for o in sizes.overrides for a in ("--set", o)],
    ]
    subprocess.run(cmd, check=True, cwd=ROOT)
    results = json.loads(out.read_text())["results"]
    return {name: {int(k): v for k, v in by_profile[sizes.profile].items()} for name, by_profile in results.items()}


def grid_wall_time(sizes: Sizes, out: Path) -> tuple[float, str]:
    """Seconds of `harness run` over a smoke-budget grid of `grid_seeds` seeds, and its first line."""
    cmd = smoke_grid_command([TASK], list(PAPER_TABLE_9), sizes.grid_seeds, out, ("--gpus", str(sizes.gpus)))
    return run_timed(cmd, "gpu_check: the grid")


def table(rates: dict[str, dict[int, float]], groups: tuple[int, ...]) -> str:
    """One Markdown table: the paper's Table 9 figure, then updates/s per seed and in all for each K."""
    head = ["algorithm", "Table 9 (A40, 1 seed)"]
    for k in groups:
        head += [f"K={k} per seed", f"K={k} all seeds"] if k > 1 else ["1 seed"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, by_k in rates.items():
        cells = [NAMES.get(name, name), f"{PAPER_TABLE_9[name]:.0f}"]
        for k in groups:
            cells += [f"{by_k[k]:.1f}", f"{by_k[k] * k:.0f}"] if k > 1 else [f"{by_k[k]:.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cpu", action="store_true", help="tiny sizes, no GPU (the check's own test path)")
    args = p.parse_args()
    sizes = CPU if args.cpu else GPU
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        rates = throughput(sizes, Path(tmp) / "throughput.json")
        measured = time.perf_counter() - started
        grid_s, grid_line = grid_wall_time(sizes, Path(tmp) / "grid")
    config = f"profile {sizes.profile}" + (f" + {', '.join(sizes.overrides)}" if sizes.overrides else "")
    print(f"\nupdates/s ({config}; {sizes.steps} updates per measurement, after a warm-up of as many):")
    print(table(rates, sizes.groups))
    print(
        f"\n{sizes.grid_seeds}-seed smoke-budget grid ({TASK}; {', '.join(NAMES.values())}; "
        f"{2 * sizes.grid_seeds} cells): {grid_s:.0f} s wall"
    )
    print(f"  its first line: {grid_line}")
    print(f"throughput part {measured:.0f} s, whole check {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
