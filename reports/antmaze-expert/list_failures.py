"""List the gate's failed antmaze-large episodes of an ant expert: task, episode, steps, distance, lowest torso z.

Usage: .venv/bin/python reports/antmaze-expert/list_failures.py EXPERT.npz [MAZE]
Episodes are the gate's own (locomaze.oracle_success_rate, seed 0: task id x 1000 + episode, 10 per task)."""

import sys
from pathlib import Path

import numpy as np

from suites import locomaze
from suites.ant_expert import ExpertPolicy
from suites.maze_oracle import MazeOracle

if __name__ == "__main__":
    act = locomaze.ant_controller(ExpertPolicy(Path(sys.argv[1])))
    env = locomaze.LocoMazeEvalEnv("ant", sys.argv[2] if len(sys.argv) > 2 else "large")
    oracle = MazeOracle(env.env.maze_map)
    for task in locomaze.eval_tasks():
        for episode in range(10):
            ob, _ = env.reset(task, 1000 * task.options["task_id"] + episode)
            lowest, success = np.inf, 0.0
            steps = 0
            while steps < env.max_episode_steps:
                steps += 1
                ob, success, done = env.step(act(ob, locomaze.oracle_direction(env.env, oracle, final_goal=True)))
                lowest = min(lowest, float(env.env.unwrapped.data.qpos[2]))
                if done:
                    break
            if not success:
                distance = float(np.linalg.norm(env.env.get_xy() - env.env.cur_goal_xy))
                print(
                    f"task {task.options['task_id']} episode {episode}: {steps} steps, "
                    f"{distance:.1f} m from the goal, lowest torso z {lowest:.2f}",
                    flush=True,
                )
