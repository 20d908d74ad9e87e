#!/usr/bin/env bash
# Regenerates the tables and figures of reports/antmaze-cpu-calibration.md from the committed rows of
# its two runs (reports/runs/antmaze-cpu-calibration/: medium and large at 50k updates;
# reports/runs/antmaze-cpu-large-200k/: large at 200k). To re-run a grid itself (after
# `harness data generate antmaze-{medium,large}-navigate --profile cpu`), use the command in its
# provenance line on a new run dir: about 15 and 40 min on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=reports/antmaze-cpu-calibration-tables.md
: > $OUT
for RUN in reports/runs/antmaze-cpu-calibration reports/runs/antmaze-cpu-large-200k; do
  NAME=$(basename $RUN)
  echo "## $NAME" >> $OUT
  echo >> $OUT
  .venv/bin/harness report $RUN --plots reports/antmaze-cpu-calibration-figures/$NAME >> $OUT
  .venv/bin/python - "$RUN" >> $OUT <<'PY'
import sys
from harness.results import load_results
rows = load_results([sys.argv[1]])
curve = rows.pivot_table(index="step", columns="task", values="score").round(1)
print("\nLearning curve (score at each evaluation, 5 tasks x 10 episodes):\n")
print("| updates | " + " | ".join(curve.columns) + " |")
print("|---:|" + "---:|" * len(curve.columns))
for step, scores in curve.iterrows():
    print(f"| {step:,} | " + " | ".join(f"{v:.0f}" for v in scores) + " |")
print()
PY
done
