#!/usr/bin/env bash
# Does a refactor keep training bit-identical? Trains the same short cpu cells (HIQL, RD-HRL with both TI
# heads; 2000 updates, evaluated at 1000 and 2000) at revision BEFORE and at the working tree, then compares
# every row field of BEFORE's rows but the timings and node (fields new in the working tree are listed), and
# every array of every checkpoint.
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
added: set[str] = set()  # fields only the working tree's rows have (new metrics): listed, not compared
for f in sorted(before.glob("rows/*/*.json")):
    a, b = json.loads(f.read_text()), json.loads((after / f.relative_to(before)).read_text())
    added |= b.keys() - a.keys()
    for k in (k for k in a.keys() if not timing(k)):
        fields, differ = fields + 1, differ + (a.get(k) != b.get(k))
if added:
    print(f"fields new in the working tree (not compared): {', '.join(sorted(added))}")
arrays = changed = 0
new_leaves: set[str] = set()  # leaves only the working tree's checkpoints have (new constants): listed
leaves = lambda f: {jax.tree_util.keystr(p): x for p, x in jax.tree_util.tree_flatten_with_path(load_checkpoint(f)[0])[0]}  # noqa: E731
for f in sorted(before.glob("checkpoints/**/*.pkl")):
    la, lb = leaves(f), leaves(after / f.relative_to(before))
    new_leaves |= lb.keys() - la.keys()
    arrays += len(la)
    changed += sum(k not in lb or not np.array_equal(np.asarray(x), np.asarray(lb[k])) for k, x in la.items())
if new_leaves:
    print(f"checkpoint leaves new in the working tree (not compared): {', '.join(sorted(new_leaves))}")
rows = len(list(before.glob("rows/*/*.json")))
print(f"rows {rows}: {fields} fields compared, {differ} differ; checkpoint arrays {arrays}, {changed} differ")
sys.exit(1 if differ or changed or not rows else 0)
EOF
