#!/usr/bin/env bash
# Does a refactor keep training bit-identical? Trains the same short cpu cells (HIQL, RD-HRL with both TI
# heads; 2000 updates, evaluated at 1000 and 2000) at revision BEFORE and at the working tree, then compares
# every row field but the timings and node, and every array of every checkpoint.
# Usage: benchmarks/refactor_identity.sh [BEFORE_REV] [TASK]   (defaults: 7160787, pointmaze-medium-navigate)
set -euo pipefail
cd "$(dirname "$0")/.."
BEFORE=${1:-7160787}
TASK=${2:-pointmaze-medium-navigate}
ROOT=$(pwd)
WORK=$(mktemp -d)
trap 'git worktree remove --force "$WORK/before-tree" >/dev/null 2>&1 || true; rm -rf "$WORK"' EXIT
git worktree add -q --detach "$WORK/before-tree" "$BEFORE"
for side in before after; do
  tree=$([ $side = before ] && echo "$WORK/before-tree" || echo "$ROOT")
  (cd "$tree" && PYTHONPATH="$tree" "$ROOT/.venv/bin/harness" run --suite pointmaze --tasks "$TASK" \
     --algos hiql,rdhrl --set rdhrl.ti_head=residual,categorical --seeds 1 --profile cpu --cpus 1 \
     --steps 2000 --eval-every 1000 --out "$WORK/$side" --quiet)
done
.venv/bin/python - "$WORK/before" "$WORK/after" <<'EOF'
import json, sys
from pathlib import Path

import jax
import numpy as np

from harness.cell import load_checkpoint

before, after = map(Path, sys.argv[1:])
timing = lambda k: k.startswith("time/") or k in ("wall_time_s", "node")  # noqa: E731
fields = differ = 0
for f in sorted(before.glob("rows/*/*.json")):
    a, b = json.loads(f.read_text()), json.loads((after / f.relative_to(before)).read_text())
    for k in (k for k in a.keys() | b.keys() if not timing(k)):
        fields, differ = fields + 1, differ + (a.get(k) != b.get(k))
arrays = changed = 0
for f in sorted(before.glob("checkpoints/**/*.pkl")):
    la = jax.tree_util.tree_leaves(load_checkpoint(f)[0])
    lb = jax.tree_util.tree_leaves(load_checkpoint(after / f.relative_to(before))[0])
    arrays, changed = arrays + max(len(la), len(lb)), changed + abs(len(la) - len(lb))
    changed += sum(not np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(la, lb))
rows = len(list(before.glob("rows/*/*.json")))
print(f"rows {rows}: {fields} fields compared, {differ} differ; checkpoint arrays {arrays}, {changed} differ")
sys.exit(1 if differ or changed or not rows else 0)
EOF
