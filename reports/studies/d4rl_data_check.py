"""A data check of the D4RL-protocol tasks on a sample (reports/antmaze-d4rl-protocol.md): generate N episodes of
1001 rows (one worker, its env steps/s), print `harness data info`'s statistics (episodes, lengths, the ant's
flips, the share of episodes reaching their goal) and draw `harness data plot`'s figure.

  HARNESS_HOME=/tmp/hh .venv/bin/python reports/studies/d4rl_data_check.py TASK N OUT_DIR
"""

import sys
import time
from pathlib import Path

from harness.data import views
from suites import d4rl_protocol as P

if __name__ == "__main__":
    task, n, out_dir = sys.argv[1], int(sys.argv[2]), Path(sys.argv[3])
    started = time.time()
    data = P.GeneratedD4RL().generate(task, "cpu", size=(n, P.EPISODE_ROWS), workers=1, progress=False)
    wall = time.time() - started
    steps = n * P.EPISODE_ROWS
    print(
        f"## {task}: {n} episodes x {P.EPISODE_ROWS} rows, "
        f"generated in {wall:.0f} s ({steps / wall:.0f} env steps/s, one worker)"
    )
    print(views.describe(data))
    print(f"plot {views.plot_dataset(data, out_dir / f'{task}-{n}ep.png')}")
