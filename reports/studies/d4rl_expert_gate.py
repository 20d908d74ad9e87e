"""The shipped ant expert's gate on D4RL's antmaze maps (reports/antmaze-d4rl-protocol.md).

Per maze, 50 noiseless episodes of the evaluation task (start (1, 1), the evaluation goal drawn per episode),
the expert led by the D4RL data protocol's waypoints (`suites.d4rl_protocol.oracle_led_episodes`); writes each
maze's card (every episode's success, steps, final distance, lowest torso height) as JSON.

  .venv/bin/python reports/studies/d4rl_expert_gate.py [MAZE ...]   # default: medium large ultra
"""

import json
import sys
import time
from pathlib import Path

from suites import d4rl_protocol

EPISODES = 50
OUT = Path(__file__).resolve().parent.parent / "antmaze-d4rl-protocol"


def gate_card(maze: str) -> dict:
    started = time.time()
    records = d4rl_protocol.oracle_led_episodes(maze, EPISODES)
    success = sum(r["success"] for r in records) / EPISODES
    return dict(maze=maze, episodes=EPISODES, success=success, wall_s=round(time.time() - started, 1), records=records)


if __name__ == "__main__":
    for maze in sys.argv[1:] or d4rl_protocol.MAZES:
        card = gate_card(maze)
        path = OUT / f"gate-{maze}.json"
        path.write_text(json.dumps(card, indent=1) + "\n")
        print(f"{maze}: success {card['success']:.2f} over {EPISODES} episodes ({card['wall_s']} s) -> {path}")
