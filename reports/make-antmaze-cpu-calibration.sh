#!/usr/bin/env bash
# Regenerates the tables and figures of reports/antmaze-cpu-calibration.md from the committed rows
# (reports/runs/antmaze-cpu-calibration/). To re-run the grid itself (about 15 min on 2 cores, after
# `harness data generate antmaze-{medium,large}-navigate --profile cpu`), use the command in its
# provenance line on a new run dir.
set -euo pipefail
cd "$(dirname "$0")/.."
RUN=reports/runs/antmaze-cpu-calibration
.venv/bin/harness report $RUN --plots reports/antmaze-cpu-calibration-figures --output reports/antmaze-cpu-calibration-tables.md
.venv/bin/python - "$RUN" >> reports/antmaze-cpu-calibration-tables.md <<'PY'
import sys
from harness.results import load_results
rows = load_results([sys.argv[1]])
curve = rows.pivot_table(index="step", columns="task", values="score").round(1)
print("\nLearning curve (score at each evaluation, 5 tasks x 10 episodes):\n")
print("| updates | " + " | ".join(curve.columns) + " |")
print("|---:|" + "---:|" * len(curve.columns))
for step, scores in curve.iterrows():
    print(f"| {step:,} | " + " | ".join(f"{v:.0f}" for v in scores) + " |")
PY
