"""Evaluation throughput: env steps/s of the batched evaluator vs a one-episode-at-a-time loop, on
the same (untrained, so episodes run to the limit) policy and the same tasks; plus grid overhead.

Usage: python benchmarks/eval_throughput.py [--algo hiql] [--episodes 10] [--grid]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time

from harness.evaluate import Evaluator, episode_seed, rollout
from harness.plugin import Spec
from harness.registry import get_algorithm
from harness.train import init_state, make_policy
from suites.pointmaze import SUITE

TASK = "pointmaze-medium-navigate"


def batched(policy, episodes: int) -> float:  # noqa: ANN001
    evaluator = Evaluator(SUITE, TASK, episodes, cell_seed=0)
    evaluator(policy)  # warm up (compile for this batch shape)
    start = time.perf_counter()
    steps = evaluator(policy).env_steps
    return steps / (time.perf_counter() - start)


def one_at_a_time(policy, episodes: int) -> float:  # noqa: ANN001
    import jax

    env = SUITE.make_env(TASK)
    tasks = SUITE.eval_tasks(TASK)
    rollout(policy, [env], [tasks[0]], [0], jax.random.PRNGKey(0))  # warm up (batch of 1)
    start, steps = time.perf_counter(), 0
    for i, task in enumerate(tasks):
        for e in range(episodes):
            steps += rollout(policy, [env], [task], [episode_seed(0, i, e, 0)], jax.random.PRNGKey(e))[1]
    return steps / (time.perf_counter() - start)


def grid_overhead(cells: int) -> float:
    """Seconds per cell spent outside training and evaluation (Ray start, data sharing, bookkeeping)."""
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run(
            [
                sys.executable,
                "-m",
                "harness.cli",
                "run",
                "--suite",
                "pointmaze",
                "--tasks",
                TASK,
                "--algos",
                "gcbc",
                "--seeds",
                str(cells),
                "--profile",
                "smoke",
                "--steps",
                "10",
                "--eval-every",
                "10",
                "--eval-episodes",
                "1",
                "--out",
                f"{out}/run",
                "--quiet",
            ],
            check=True,
            capture_output=True,
        )
        return (time.perf_counter() - start) / cells


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--algo", default="hiql")
    p.add_argument("--episodes", type=int, default=10, help="episodes per evaluation task (5 tasks)")
    p.add_argument("--grid", action="store_true", help="also measure the grid's per-cell overhead")
    args = p.parse_args()
    algo = get_algorithm(args.algo)
    config = algo.config("cpu")
    state, _ = init_state(algo, Spec(2, 2), config, 0)
    policy = make_policy(algo, state)
    b = batched(policy, args.episodes)
    s = one_at_a_time(policy, args.episodes)
    print(
        f"{args.algo}: batched {b:.0f} env steps/s ({5 * args.episodes} envs in lockstep), "
        f"one episode at a time {s:.0f} env steps/s: {b / s:.1f}x"
    )
    if args.grid:
        print(f"grid overhead: {grid_overhead(4):.1f} s per cell (4 smoke cells of 10 updates, local Ray)")


if __name__ == "__main__":
    main()
