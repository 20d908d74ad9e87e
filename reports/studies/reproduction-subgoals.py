"""What a high-level head proposes on training data, against the data's own target.

Usage: .venv/bin/python reports/studies/reproduction-subgoals.py RUN_DIR CELL_ID [--head pi-h|ti]
       [--goal-ahead 300] [--samples 5000]

It takes states s_t of the cell's dataset whose trajectory goes on for at least `--goal-ahead` steps,
with the goal g = s_{t+goal-ahead} (a goal the data reaches from s_t). Needs the cell's checkpoint
(not committed: re-run the grid from its provenance command).

--head pi-h (HGCBC, RD-HGCBC): pi^h's mean subgoal against the data's s_{t+H}: the mean distance of
each from s_t, and the mean squared error of "stay at s_t" and of pi^h's subgoal against s_{t+H}. A
pi^h whose subgoal is barely off s_t gives pi^l nothing to walk towards.

--head ti (RD-HRL): TI's most likely g^TI (the mean of the residual or absolute head, the arg-max
region of the categorical one; before the near-goal switch to g) against its training target s_z for
the same (s_t, g), from `rdhrl.ti_batch` itself at the cell's ti_target (at the default: the first
entry of another region >= H steps ahead, or g where g comes first; TRE is re-run with the cell's
config). In the maze plane it prints the share of g^TI inside a wall cell (the data's states are never
there); the mean distance from s_t of g^TI, s_z and s_{t+H}; the mean cosine of each of those steps
with g - s_t (a TI that heads straight at g, through walls, keeps a cosine near 1 where the data's
route turns away from g); and |g^TI - s_z|.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from algorithms import hiql, rdhrl
from harness.data.dataset import GoalDataset
from harness.data.maze import maze_of, plane_dims
from harness.data.views import in_wall
from harness.registry import get_suite
from harness.results import ResultsStore
from harness.rollouts import load_cell, load_state


def mean_dist(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b, axis=1).mean())


def cosine(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a * b).sum(-1) / np.maximum(np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1), 1e-9)


def pi_h_report(state: Any, data: GoalDataset, idx: np.ndarray, ahead: int) -> list[str]:
    if state.config.rep_dim is not None:
        raise SystemExit(f"pi^h proposes subgoals in phi's space (rep_dim {state.config.rep_dim}), not states")
    h = state.config.waysteps
    s, target, goal = (data.observations[i] for i in (idx, idx + h, idx + ahead))
    nets = hiql.state_networks(state)
    sub = np.asarray(nets.high_actor.apply(state.params["high_actor"], jnp.asarray(s), jnp.asarray(goal)))
    mse = lambda a, b: float(np.square(a - b).mean())  # noqa: E731
    return [
        f"H = {h}",
        f"  mean |s_(t+H) - s_t| = {mean_dist(target, s):.2f}; mean |pi^h subgoal - s_t| = {mean_dist(sub, s):.2f}",
        f"  MSE against s_(t+H): stay at s_t {mse(s, target):.2f}, pi^h's subgoal {mse(sub, target):.2f}",
    ]


def ti_report(state: Any, data: GoalDataset, idx: np.ndarray, ahead: int) -> list[str]:
    if not state.config.use_ti:
        raise SystemExit("this cell has no TI (use_ti=False)")
    maze, dims, h = maze_of(data.meta), plane_dims(data), state.config.waysteps
    s, goal = jnp.asarray(data.observations[idx]), jnp.asarray(data.observations[idx + ahead])
    g_ti = np.asarray(rdhrl.ti_prediction(state, s, rdhrl.ti_head_output(state, state.params["ti"], s, goal), goal))
    tables = {
        **rdhrl.prepare(data, state.config).tables,
        "end_index": data.end_index,
        "observations": data.observations,
    }
    batch = {  # g = s_(t+ahead) on the own trajectory, as a non-random HIQL high-level goal
        "indices": idx,
        "high_actor_goal_index": idx + ahead,
        "high_actor_random": np.zeros(len(idx), bool),
        "high_actor_goals": data.observations[idx + ahead],
        "high_actor_targets": data.observations[idx + h],
    }
    z = np.asarray(rdhrl.ti_batch(batch, tables, state.config)["ti_target_index"])  # TI's training target s_z
    xy, goal_xy = data.observations[idx][:, dims], data.observations[idx + ahead][:, dims]
    points = {
        "g^TI": g_ti[:, dims],
        "s_z": data.observations[z][:, dims],
        f"s_(t+{h})": data.observations[idx + h][:, dims],
    }
    walls = f"{in_wall(points['g^TI'], maze).mean():.1%}" if maze is not None else "n/a (no maze)"
    dist = ", ".join(f"{k} {mean_dist(v, xy):.2f}" for k, v in points.items())
    cos = ", ".join(f"{k} {cosine(v - xy, goal_xy - xy).mean():.2f}" for k, v in points.items())
    return [
        f"ti_head {state.config.ti_head}",
        f"  g^TI in a wall cell: {walls}",
        f"  mean distance from s_t: {dist}",
        f"  mean cosine of (point - s_t) with (g - s_t): {cos}",
        f"  mean |g^TI - s_z| = {mean_dist(points['g^TI'], points['s_z']):.2f}",
    ]


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("run_dir", type=Path)
    p.add_argument("cell")
    p.add_argument("--head", choices=("pi-h", "ti"), default="pi-h")
    p.add_argument("--goal-ahead", type=int, default=300)
    p.add_argument("--samples", type=int, default=5000)
    args = p.parse_args()
    cell, _ = load_cell(args.run_dir, args.cell)
    state, step = load_state(ResultsStore(args.run_dir), cell, None)
    data = get_suite(cell.suite).dataset(cell.task, cell.profile)
    idx = np.random.default_rng(0).integers(0, data.size, args.samples)
    idx = idx[data.end_index[idx] - idx > args.goal_ahead]
    lines = (pi_h_report if args.head == "pi-h" else ti_report)(state, data, idx, args.goal_ahead)
    print(f"{args.cell} at step {step}: {len(idx)} states, g = s_(t+{args.goal_ahead}), {lines[0]}")
    print("\n".join(lines[1:]))


if __name__ == "__main__":
    main()
