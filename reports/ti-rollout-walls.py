"""Issue 28's rollout measure: for each cell's checkpoint, every evaluation episode replayed with the env
seeds its evaluation used (`harness.rollouts.replay`), and from them
- the share of failed-episode steps whose held g^TI lies inside a wall cell (the issue's bar: <= 2 %),
- the stalls: failed episodes whose position std over their last 200 steps is below --stall-std x-y units
  (a maze cell is 4 x-y units).

Usage: .venv/bin/python reports/ti-rollout-walls.py RUN_DIR CELL_ID [CELL_ID ...] [--step S] [--stall-std X]
       [--acting ti_reached_distance=1.0]
Prints one Markdown row per cell (cells without g^TI, such as HIQL, give the stalls only)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from harness.data.maze import Maze
from harness.data.views import in_wall
from harness.rollouts import STALL_WINDOW, Episode, replay

TARGET = "g^TI"


def wall_share(failed: list[Episode], maze: Maze) -> float | None:
    """The share of the failed episodes' steps whose g^TI is inside a wall (None: no g^TI recorded)."""
    held = [ep.targets[TARGET] for ep in failed if TARGET in ep.targets]
    if not failed or not held:
        return None
    return float(np.concatenate([in_wall(t, maze) for t in held]).mean())


def stalled(ep: Episode, limit: float) -> bool:
    """Whether the episode's position std over its last STALL_WINDOW steps is below `limit` (x-y units)."""
    return len(ep.xy) >= STALL_WINDOW and float(ep.xy[-STALL_WINDOW:].std(0).max()) < limit


def measure(run_dir: Path, cell_id: str, step: int | None, stall_std: float, acting: dict[str, str]) -> str:
    episodes, maze, saved = replay(run_dir, cell_id, step, acting=acting)
    failed = [ep for ep in episodes if ep.success_step is None]
    share = wall_share(failed, maze)
    steps = sum(len(ep.xy) for ep in failed)
    stalls = sum(stalled(ep, stall_std * maze.unit) for ep in failed)
    share_text = "–" if share is None else f"{100 * share:.1f} %"
    return (
        f"| {cell_id} | {saved} | {len(episodes) - len(failed)}/{len(episodes)} | {steps} | {share_text} "
        f"| {stalls}/{len(failed)} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("cells", nargs="+")
    parser.add_argument("--step", type=int, default=None, help="checkpoint step (default: the latest)")
    parser.add_argument(
        "--stall-std",
        type=float,
        default=0.5,
        help="stall: tail position std below this many x-y units (a maze cell is 4)",
    )
    parser.add_argument(
        "--acting", action="append", default=[], help="FIELD=VALUE: an acting-only config field for the replay"
    )
    args = parser.parse_args()
    acting = dict(a.split("=", 1) for a in args.acting)  # typed by the config (Algorithm.acting_config)
    print("| cell | step | succeeded | failed-episode steps | g^TI in a wall | stalled failures |")
    print("|---|---:|---:|---:|---:|---:|")
    for cell_id in args.cells:
        print(measure(args.run_dir, cell_id, args.step, args.stall_std, acting), flush=True)


if __name__ == "__main__":
    main()
