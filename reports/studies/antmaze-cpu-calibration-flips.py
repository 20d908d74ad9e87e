"""How often the ant ends upside down: in a trained cell's evaluation episodes, and in a generated dataset.

A flipped ant cannot walk on, so an episode that ends flipped is a failure of the low-level policy,
whatever the subgoals were. Upside down = the torso's up axis points below the horizon
(1 - 2 (qx^2 + qy^2) < 0 for the torso quaternion w, x, y, z).

Usage:
  .venv/bin/python reports/studies/antmaze-cpu-calibration-flips.py RUN_DIR CELL [STEP]   # 10 episodes per task
  .venv/bin/python reports/studies/antmaze-cpu-calibration-flips.py --data TASK           # the cpu dataset
Checkpoints are not committed: re-run the cell's grid first (its command is in RUN_DIR/manifest.json).
"""

import sys
from pathlib import Path

import jax
import numpy as np

from harness.data.views import episode_any, upside_down
from harness.evaluate import episode_seed, rollout_steps
from harness.registry import get_algorithm, get_suite
from harness.results import ResultsStore
from harness.rollouts import load_cell, load_state
from harness.train import make_policy

EPISODES_PER_TASK = 10
SEED = 7  # env seeds apart from the grid's own evaluations


def evaluation_flips(run_dir: Path, cell_id: str, step: int | None) -> str:
    cell, _ = load_cell(run_dir, cell_id)
    state, saved = load_state(ResultsStore(run_dir), cell, step)
    suite = get_suite(cell.suite)
    tasks = suite.eval_tasks(cell.task)
    plan = [(i, e) for i in range(len(tasks)) for e in range(EPISODES_PER_TASK)]
    envs = [suite.make_env(cell.task) for _ in plan]
    seeds = [episode_seed(SEED, i, e, 0) for i, e in plan]
    policy = make_policy(get_algorithm(cell.algo), state)
    progress, _ = rollout_steps(policy, envs, [tasks[i] for i, _ in plan], seeds, jax.random.PRNGKey(SEED))
    flipped = upside_down(np.stack([env.env.unwrapped.data.qpos[3:7] for env in envs]))
    failed = progress < 1.0
    return (
        f"{cell_id} at step {saved}: success {progress.mean():.2f} over {len(plan)} episodes; "
        f"ended upside down {flipped.mean():.2f}; failures that are flips {flipped[failed].sum()}/{failed.sum()}"
    )


def dataset_flips(task: str) -> str:
    data = get_suite("antmaze").dataset(task, "cpu")
    flipped = upside_down(np.asarray(data.observations)[:, 3:7])  # obs: xy, z, torso quaternion, ...
    episodes = episode_any(flipped, np.asarray(data.episode_ends, dtype=bool))
    return f"{task} (cpu data): states upside down {flipped.mean():.3f}; episodes with a flip {episodes.mean():.3f}"


if __name__ == "__main__":
    if sys.argv[1] == "--data":
        print(dataset_flips(sys.argv[2]))
    else:
        print(evaluation_flips(Path(sys.argv[1]), sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else None))
