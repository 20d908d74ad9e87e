"""Evaluation throughput: env steps/s of the batched evaluator vs a one-episode-at-a-time loop, on
the same (untrained, so episodes run to the limit) policy and the same tasks. A grid's per-cell
overhead is benchmarks/grid_overhead.py's.

Usage: python benchmarks/eval_throughput.py [--task pointmaze-medium-navigate] [--algo hiql] [--episodes 10]
"""

from __future__ import annotations

import argparse
import time

from harness.evaluate import Evaluator, episode_seed, rollout
from harness.plugin import Spec
from harness.registry import get_algorithm, suite_of_task
from harness.train import init_state, make_policy


def batched(policy, suite, task: str, episodes: int) -> float:  # noqa: ANN001
    evaluator = Evaluator(suite, task, episodes, cell_seed=0)
    evaluator(policy)  # warm up (compile for this batch shape)
    start = time.perf_counter()
    steps = evaluator(policy).env_steps
    return steps / (time.perf_counter() - start)


def one_at_a_time(policy, suite, task: str, episodes: int) -> float:  # noqa: ANN001
    import jax

    env = suite.make_env(task)
    tasks = suite.eval_tasks(task)
    rollout(policy, [env], [tasks[0]], [0], jax.random.PRNGKey(0))  # warm up (batch of 1)
    start, steps = time.perf_counter(), 0
    for i, task in enumerate(tasks):
        for e in range(episodes):
            steps += rollout(policy, [env], [task], [episode_seed(0, i, e, 0)], jax.random.PRNGKey(e))[1]
    return steps / (time.perf_counter() - start)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--algo", default="hiql")
    p.add_argument("--episodes", type=int, default=10, help="episodes per evaluation task (5 tasks)")
    p.add_argument("--task", default="pointmaze-medium-navigate")
    args = p.parse_args()
    algo, suite = get_algorithm(args.algo), suite_of_task(args.task)
    data = suite.dataset(args.task, "smoke")  # only its shapes are used
    state, _ = init_state(algo, Spec(data.obs_dim, data.action_dim), algo.config("cpu"), 0)
    policy = make_policy(algo, state)
    b = batched(policy, suite, args.task, args.episodes)
    s = one_at_a_time(policy, suite, args.task, args.episodes)
    print(
        f"{args.algo} on {args.task}: batched {b:.0f} env steps/s ({5 * args.episodes} envs in lockstep), "
        f"one episode at a time {s:.0f} env steps/s: {b / s:.1f}x"
    )


if __name__ == "__main__":
    main()
