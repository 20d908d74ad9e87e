#!/usr/bin/env bash
# Set up everything on a fresh machine: a Python 3.11 virtual environment in .venv with the harness,
# its dependencies (JAX CPU, MuJoCo, Ray, ...), the dev tools, the CPU build of torch and the example plugin.
set -euo pipefail
cd "$(dirname "$0")"
PYTHON="${PYTHON:-python3.11}"
command -v "$PYTHON" >/dev/null 2>&1 || PYTHON=python3
"$PYTHON" -c 'import sys; assert sys.version_info[:2] == (3, 11), "Python 3.11 is required"'
[ -d .venv ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install --quiet --upgrade pip
# torch==2.13.0 is the CPU build (an unpinned torch would pull a multi-GB CUDA build).
.venv/bin/python -m pip install --quiet -e ".[dev,torch]"
.venv/bin/python -m pip install --quiet --no-deps -e ./examples/torch_gcbc
echo "set up: .venv ready; try: .venv/bin/harness list algorithms"
