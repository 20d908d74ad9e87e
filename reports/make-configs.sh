#!/usr/bin/env bash
# reports/configs.md: every task x algorithm's resolved cpu and paper configs (`harness list configs`), with the
# plugins registered by entry points only (HARNESS_PLUGINS unset). tests/test_configs_doc.py checks it is current.
set -euo pipefail
cd "$(dirname "$0")/.."
env -u HARNESS_PLUGINS .venv/bin/harness list configs >reports/configs.md
echo "wrote reports/configs.md"
