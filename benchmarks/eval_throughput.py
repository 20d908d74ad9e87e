"""Evaluation throughput: env steps/s of the batched evaluator vs a one-episode-at-a-time loop, on
the same (untrained, so episodes run to the limit) policy and the same tasks, and the memory the
evaluator's envs hold; with `--cap N`, also the evaluator holding N envs (episodes in waves, as a suite
with `CapsEvalEnvs` runs them). A grid's per-cell overhead is benchmarks/grid_overhead.py's.

Usage: python benchmarks/eval_throughput.py [--task pointmaze-medium-navigate] [--algo hiql] [--episodes 10]
           [--cap N] [--modes batched,single]
"""

from __future__ import annotations

import argparse
import os
import time

from harness.evaluate import Evaluator, episode_seed, rollout_steps
from harness.plugin import Spec
from harness.registry import get_algorithm, suite_of_task
from harness.train import init_state, make_policy


class Capped:
    """`suite` with `eval_env_cap` set (the `CapsEvalEnvs` capability), or removed where `cap` is None."""

    def __init__(self, suite, cap: int | None) -> None:  # noqa: ANN001
        self.suite = suite
        if cap is not None:
            self.eval_env_cap = cap

    def __getattr__(self, name: str):  # noqa: ANN204
        if name == "eval_env_cap":
            raise AttributeError(name)
        return getattr(self.suite, name)


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def batched(policy, suite, task: str, episodes: int) -> tuple[float, int, float]:  # noqa: ANN001
    """env steps/s, envs held, MB those envs hold (RSS growth while the evaluator is made)."""
    before = rss_mb()
    evaluator = Evaluator(suite, task, episodes, cell_seed=0)
    held = rss_mb() - before
    evaluator(policy)  # warm up (compile for this batch shape)
    start = time.perf_counter()
    steps = evaluator(policy).env_steps
    return steps / (time.perf_counter() - start), len(evaluator.envs[0]), held


def one_at_a_time(policy, suite, task: str, episodes: int) -> float:  # noqa: ANN001
    import jax

    env = suite.make_env(task)
    tasks = suite.eval_tasks(task)
    rollout_steps(policy, [env], [tasks[0]], [0], jax.random.PRNGKey(0))  # warm up (batch of 1)
    start, steps = time.perf_counter(), 0
    for i, task in enumerate(tasks):
        for e in range(episodes):
            steps += int(
                rollout_steps(policy, [env], [task], [episode_seed(0, i, e, 0)], jax.random.PRNGKey(e))[1].sum()
            )
    return steps / (time.perf_counter() - start)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--algo", default="hiql")
    p.add_argument("--episodes", type=int, default=10, help="episodes per evaluation task (5 tasks)")
    p.add_argument("--task", default="pointmaze-medium-navigate")
    p.add_argument("--cap", type=int, help="also run the evaluator holding this many envs (episodes in waves)")
    p.add_argument("--modes", default="batched,single", help="of batched, single (one episode at a time)")
    args = p.parse_args()
    algo, suite = get_algorithm(args.algo), suite_of_task(args.task)
    data = suite.dataset(args.task, "smoke")  # only its shapes are used
    state, _ = init_state(algo, Spec(data.obs_dim, data.action_dim), algo.config("cpu"), 0)
    policy = make_policy(algo, state)
    modes = args.modes.split(",")
    runs = ([args.cap] if args.cap else []) + ([None] if "batched" in modes else [])  # the small one first
    for cap in runs:
        rate, envs, held = batched(policy, Capped(suite, cap), args.task, args.episodes)
        how = "in one lockstep batch" if cap is None else f"in waves of {envs} (--cap {cap})"
        print(
            f"{args.algo} on {args.task}: {rate:.0f} env steps/s, {5 * args.episodes} episodes {how}, "
            f"{envs} envs holding {held:.0f} MB",
            flush=True,
        )
    if "single" in modes:
        s = one_at_a_time(policy, suite, args.task, args.episodes)
        print(f"{args.algo} on {args.task}: one episode at a time {s:.0f} env steps/s")


if __name__ == "__main__":
    main()
