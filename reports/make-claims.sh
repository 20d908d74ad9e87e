#!/usr/bin/env bash
# Regenerates reports/claims.md: each claim of the paper that the committed rows under reports/runs/
# test, the paper's numbers beside the harness's, paired by seed (reports/claims.py), and writes its summary
# between the <!-- claims:start --> and <!-- claims:end --> lines of reports/reproduction.md and README.md
# (a file without them is left alone). tests/test_claims.py checks the committed files are current.
set -euo pipefail
cd "$(dirname "$0")/.."
.venv/bin/python reports/claims.py
