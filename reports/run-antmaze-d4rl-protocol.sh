#!/usr/bin/env bash
# The grids of reports/antmaze-d4rl-protocol.md, in the order the issue sets, each resumable (a finished cell is
# skipped, so rerunning after a stop goes on where it left off). STAGE picks one:
#   calibration  HIQL on antmaze-ultra-diverse-gen, 1 seed, 500k updates evaluated every 25k: where its curve
#                leaves 0 sets the ultra tasks' cpu budget (about 2.4 h on one core by `--dry-run`).
#   table        the Table 1 grid, HIQL and RD-HRL first (they carry the paper's claims; `--dry-run` prices
#                the whole grid at about 25 machine-hours, 49 h of cell time): medium and large 3 seeds, ultra
#                5 seeds; then GCBC and GC-IQL on medium and large, 3 seeds. Run it after the calibration.
# RD-HRL runs as its default stands when the cell starts (the fidelity issue's decision): run the table after it.
# CODE=DIR runs the code of another checkout (a git worktree at a fixed commit); rows go to this checkout.
# Tables: reports/make-antmaze-d4rl-protocol.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
CODE=${CODE:-$PWD}
H="env PYTHONPATH=$CODE $PWD/.venv/bin/harness"
RUNS=$PWD/reports/runs
MEDIUM_LARGE=antmaze-medium-diverse-gen,antmaze-medium-play-gen,antmaze-large-diverse-gen,antmaze-large-play-gen
ULTRA=antmaze-ultra-diverse-gen,antmaze-ultra-play-gen
cd "$CODE"
case "${STAGE:?set STAGE=calibration or STAGE=table}" in
  calibration)
    $H run --suite antmaze --tasks antmaze-ultra-diverse-gen --algos hiql --seeds 1 --profile cpu \
      --steps 500000 --eval-every 25000 --out "$RUNS/antmaze-d4rl-ultra-calibration" ;;
  table)
    T=(--suite antmaze --profile cpu --cpus 1 --out "$RUNS/antmaze-d4rl-protocol-table1")
    $H run "${T[@]}" --tasks "$MEDIUM_LARGE" --algos hiql,rdhrl --seeds 3
    $H run "${T[@]}" --tasks "$ULTRA" --algos hiql,rdhrl --seeds 5
    $H run "${T[@]}" --tasks "$MEDIUM_LARGE" --algos gcbc,gciql --seeds 3 ;;
  *) echo "STAGE must be calibration or table, not $STAGE" >&2; exit 2 ;;
esac
