#!/usr/bin/env bash
# Regenerates the tables and figures of reports/rdhrl-diagnosis.md from the committed rows
# (reports/runs/rdhrl-diagnosis*/). The rollout figures need the runs' checkpoints, which are not
# committed: re-run the grids (commands in the provenance lines) to make them.
set -euo pipefail
cd "$(dirname "$0")/.."
H=.venv/bin/harness
RUNS="reports/runs/rdhrl-diagnosis-hiql reports/runs/rdhrl-diagnosis"
FIG=reports/rdhrl-diagnosis-figures
METRICS=ti_error,ti_stay_error,ti_beats_stay,ti_clip_frac,ti_fallback_frac,ti_valid_frac,ti_goal_frac,ti_distance
$H report $RUNS --preset diagnosis --metrics $METRICS --plots $FIG --output reports/rdhrl-diagnosis-tables.md
if [ -d reports/runs/rdhrl-diagnosis/checkpoints ]; then
  for task in pointmaze-medium-navigate pointmaze-medium-stitch pointmaze-large-stitch; do
    for cell in "$task"__rdhrl__seed0 "$task"__rdhrl-paper__seed0 "$task"__rdhrl-paper__te_reward-negative,direct_goal_steps-none__seed0; do
      [ -d reports/runs/rdhrl-diagnosis/checkpoints/$cell ] || continue
      $H rollouts reports/runs/rdhrl-diagnosis --cell "$cell" --episodes 5 --out $FIG/rollouts-$cell.png \
        > $FIG/rollouts-$cell.txt
    done
  done
fi
