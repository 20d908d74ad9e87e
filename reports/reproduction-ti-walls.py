"""Where RD-HRL's TI puts its decision-level target g^TI, on training data: in walls, and which way.

Usage: .venv/bin/python reports/reproduction-ti-walls.py RUN_DIR CELL_ID [--goal-ahead 400] [--samples 5000]

For states s_t of the cell's dataset whose trajectory goes on for at least `--goal-ahead` steps, with the
goal g = s_{t+goal-ahead} (a goal the data reaches from s_t), it takes TI's most likely g^TI (the mean of
the residual or absolute head, the arg-max region of the categorical one; before the near-goal switch
to g) and prints, in the maze plane:
  * the share of g^TI inside a wall cell (the data's own states are never there);
  * the mean distance |g^TI - s_t|, beside that of TI's training target s_z for the same (s_t, g)
    (`rdhrl.ti_batch`'s rule: the first entry of another region >= H steps ahead, or g where g comes
    first; TRE is re-run with the cell's config) and of the data's s_{t+H};
  * the mean cosine between g^TI - s_t and g - s_t, beside the same cosine for s_z and s_{t+H}:
    a TI that heads straight at g, through walls, has a cosine near 1 where the data's corridors
    turn away from g;
  * the mean distance |g^TI - s_z|.
Needs the cell's checkpoint (not committed: re-run the grid from its provenance command).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from algorithms import rdhrl
from harness.data.maze import maze_of, plane_dims
from harness.data.views import in_wall
from harness.registry import get_suite
from harness.results import ResultsStore
from harness.rollouts import load_cell, load_state


def cosine(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a * b).sum(-1) / np.maximum(np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1), 1e-9)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("run_dir", type=Path)
    p.add_argument("cell")
    p.add_argument("--goal-ahead", type=int, default=400)
    p.add_argument("--samples", type=int, default=5000)
    args = p.parse_args()
    cell, _ = load_cell(args.run_dir, args.cell)
    state, step = load_state(ResultsStore(args.run_dir), cell, None)
    if not state.config.use_ti:
        raise SystemExit(f"{cell.algo} has no TI (use_ti=False)")
    data = get_suite(cell.suite).dataset(cell.task, cell.profile)
    maze, dims, h = maze_of(data.meta), plane_dims(data), state.config.waysteps
    idx = np.random.default_rng(0).integers(0, data.size, args.samples)
    idx = idx[data.end_index[idx] - idx > args.goal_ahead]
    s, goal = data.observations[idx], data.observations[idx + args.goal_ahead]
    out = rdhrl.ti_head_output(state, state.params["ti"], jnp.asarray(s), jnp.asarray(goal))
    g_ti = np.asarray(rdhrl.ti_prediction(state, out, jnp.asarray(goal)))
    tables = rdhrl.prepare(data, state.config).tables
    z = np.where(tables["far_entry_valid"][idx], tables["far_entry_index"][idx], idx + args.goal_ahead)
    z = np.minimum(z, idx + args.goal_ahead)  # ti_goal_clip: g where g comes first
    plane = {name: data.observations[i][:, dims] for name, i in (("s_t", idx), ("s_z", z), (f"s_(t+{h})", idx + h))}
    xy, ti_xy, goal_xy = plane["s_t"], g_ti[:, dims], goal[:, dims]
    walls = f"{in_wall(ti_xy, maze).mean():.1%}" if maze is not None else "n/a (no maze)"
    head = state.config.ti_head
    print(f"{args.cell} at step {step} (ti_head {head}): {len(idx)} states, g = s_(t+{args.goal_ahead})")
    print(f"  g^TI in a wall cell: {walls}")
    points = {"g^TI": ti_xy, **{k: v for k, v in plane.items() if k != "s_t"}}
    dist = ", ".join(f"{k} {np.linalg.norm(v - xy, axis=1).mean():.2f}" for k, v in points.items())
    cos = ", ".join(f"{k} {cosine(v - xy, goal_xy - xy).mean():.2f}" for k, v in points.items())
    print(f"  mean distance from s_t: {dist}")
    print(f"  mean cosine of (point - s_t) with (g - s_t): {cos}")
    print(f"  mean |g^TI - s_z| = {np.linalg.norm(ti_xy - plane['s_z'], axis=1).mean():.2f}")


if __name__ == "__main__":
    main()
