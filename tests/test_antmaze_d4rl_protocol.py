"""D4RL's antmaze protocol (suites/d4rl_protocol.py): the ultra evaluation goal as HIQL draws it."""

from __future__ import annotations

import numpy as np

from harness.suite import EvalTask
from suites.antmaze import AntMazeEvalEnv, env_to_d4rl_xy, ultra_d4rl_map


def test_ultra_evaluation_goal_is_hiqls() -> None:
    """HIQL's d4rl_ext (TAP's shifted `_rowcol_to_xy`): D4RL-frame x in [51, 52.5], y in [35, 36.5]."""
    env = AntMazeEvalEnv("antmaze-ultra-diverse")
    goals = []
    for seed in range(40):
        env.reset(EvalTask("d4rl-goal"), seed)
        goals.append(env_to_d4rl_xy(env.goal_xy, ultra_d4rl_map()))
    goals = np.array(goals)
    assert np.all(goals >= [51.0, 35.0]) and np.all(goals <= [52.5, 36.5]), (goals.min(0), goals.max(0))
    assert np.ptp(goals, axis=0).min() > 0.8  # drawn per episode, over most of the box
