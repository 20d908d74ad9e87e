#!/usr/bin/env bash
# The decision grid of rdhrl-fidelity2.md (section 2) on pointmaze-large-stitch (cpu profile, 50k updates, 5 seeds), run seed pair by
# seed pair so that a stop leaves whole pairs: RD-HRL with TE at region entries (today's default) and at every
# state (the residual head with the new TE), and HIQL seeds 3-4 (seeds 0-2 are fidelity2-ti's, same machine kind).
# CODE=DIR runs the code of another checkout (a git worktree at a fixed commit, so that edits in this one do not
# reach cells that start later); the rows go to this checkout's run dir. Tables: reports/make-fidelity2.sh.
# STAGE=categorical runs only the fourth arm, the categorical head with class g weighed by Eq. 10, seeds
# SEEDS (default 0,1,2,3,4).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=$PWD/reports/runs/fidelity2-decision-pointmaze-large-stitch
CODE=${CODE:-$PWD}
H="env PYTHONPATH=$CODE $PWD/.venv/bin/harness"
ARGS=(--suite pointmaze --tasks pointmaze-large-stitch --profile cpu --cpus 1 --out "$OUT")
cd "$CODE"
if [ "${STAGE:-}" = categorical ]; then
  $H run "${ARGS[@]}" --algos rdhrl --set rdhrl.ti_head=categorical --set rdhrl.ti_goal_class_weight=eq10 \
    --seed-list "${SEEDS:-0,1,2,3,4}"
  exit
fi
$H run "${ARGS[@]}" --algos rdhrl --set rdhrl.te_starts=entries,every-state --seed-list 0,1
$H run "${ARGS[@]}" --algos rdhrl --set rdhrl.te_starts=entries,every-state --seed-list 2,3
$H run "${ARGS[@]}" --algos hiql,rdhrl --set rdhrl.te_starts=entries,every-state --seed-list 3,4
