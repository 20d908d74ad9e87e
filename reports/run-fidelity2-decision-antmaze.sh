#!/usr/bin/env bash
# The decision grid of rdhrl-fidelity2.md (section 2) on antmaze-large-navigate (cpu profile, 200k updates,
# 5 seeds): HIQL, RD-HRL with TE at region entries (today's default) and at every state (the residual head with
# the new TE). Run seed by seed, so that each seed's three arms run on one machine; a stop between a seed's
# HIQL and RD-HRL cells (HIQL runs two seeds at a time) leaves a seed whose arms may end on two machine kinds:
# rows differ across kinds, so rerun that seed's HIQL cell on the kind of its RD-HRL cells.
# A finished cell is skipped (the grid resumes), so rerunning the script after a stop goes on where it left off.
# CODE=DIR runs the code of another checkout (a git worktree at a fixed commit); the rows go to this checkout's
# run dir. Tables: reports/make-fidelity2.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=$PWD/reports/runs/fidelity2-decision-antmaze-large-navigate
CODE=${CODE:-$PWD}
H="env PYTHONPATH=$CODE $PWD/.venv/bin/harness"
ARGS=(--suite antmaze --tasks antmaze-large-navigate --profile cpu --cpus 1 --out "$OUT")
RDHRL=(--algos rdhrl --set rdhrl.te_starts=entries,every-state)
cd "$CODE"
# Ordered so that both cores stay busy: the two RD-HRL arms (about equal length) side by side, HIQL two seeds at
# a time; seed 4's three cells last, HIQL beside the first RD-HRL arm.
$H run "${ARGS[@]}" "${RDHRL[@]}" --seed-list 0
$H run "${ARGS[@]}" --algos hiql --seed-list 0,1
$H run "${ARGS[@]}" "${RDHRL[@]}" --seed-list 1
$H run "${ARGS[@]}" "${RDHRL[@]}" --seed-list 2
$H run "${ARGS[@]}" --algos hiql --seed-list 2,3
$H run "${ARGS[@]}" "${RDHRL[@]}" --seed-list 3
$H run "${ARGS[@]}" --algos hiql,rdhrl --set rdhrl.te_starts=entries,every-state --seed-list 4
