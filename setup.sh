#!/usr/bin/env bash
# Set up everything on a fresh machine: a Python 3.11 virtual environment in .venv with the exact package
# versions of requirements.lock (JAX CPU, MuJoCo, Ray, ..., the dev tools, the CPU build of torch, the
# `bench` extra), then the harness and the example plugin as editable installs. Run again when nothing
# changed (same lock, pyproject files and setup.sh, every locked version installed) it only checks: seconds.
#
#   ./setup.sh                  set up .venv (or check it)
#   ./setup.sh --refresh-lock   rewrite requirements.lock from the versions .venv holds now (README: "The lock")
#
# VENV (default .venv) and PYTHON (default python3.11) choose the environment and the interpreter making it.
set -euo pipefail
cd "$(dirname "$0")"
VENV="${VENV:-.venv}"
LOCK=requirements.lock
STAMP="$VENV/.setup-stamp"

if [ "${1:-}" = "--refresh-lock" ]; then
  {
    echo "# The exact package set ./setup.sh installs (pip install --no-deps -r requirements.lock, then the"
    echo "# editable harness and examples/torch_gcbc, which are not listed). Made by ./setup.sh --refresh-lock"
    echo "# from a working .venv; pyproject.toml keeps the lower bounds. torch is the CPU build (PyTorch's CPU"
    echo "# index, https://download.pytorch.org/whl/cpu, where your pip does not find it); ml-collections and"
    echo "# distrax (+ chex, tfp-nightly) are the \`bench\` extra, used only by benchmarks/."
    "$VENV/bin/python" -m pip freeze --all --exclude-editable --exclude rdhrl-harness --exclude harness-torch-gcbc
  } >"$LOCK.tmp"
  mv "$LOCK.tmp" "$LOCK"
  echo "wrote $LOCK: $(grep -c '==' "$LOCK") packages from $VENV"
  exit 0
fi

key="$(cat setup.sh "$LOCK" pyproject.toml examples/torch_gcbc/pyproject.toml | sha256sum | cut -d' ' -f1)"
if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$key" ] && "$VENV/bin/python" -m harness.environment "$LOCK" >/dev/null; then
  echo "set up: $VENV already holds $LOCK and the harness; nothing to do"
  exit 0
fi

PYTHON="${PYTHON:-python3.11}"
command -v "$PYTHON" >/dev/null 2>&1 || PYTHON=python3
"$PYTHON" -c 'import sys; assert sys.version_info[:2] == (3, 11), "Python 3.11 is required"'
[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
rm -f "$STAMP"
"$VENV/bin/python" -m pip install --quiet "$(grep '^pip==' "$LOCK")"  # the locked pip first, then the rest with it
"$VENV/bin/python" -m pip install --quiet --no-deps -r "$LOCK"
"$VENV/bin/python" -m pip install --quiet --no-deps -e . -e ./examples/torch_gcbc
# The lock must hold every dependency (it was installed without resolving): a missing one fails here.
"$VENV/bin/python" -m pip check || {
  echo "setup.sh: $LOCK lacks a dependency above; install it into $VENV, then ./setup.sh --refresh-lock" >&2
  exit 1
}
"$VENV/bin/python" -m harness.environment "$LOCK"
echo "$key" >"$STAMP"
echo "set up: $VENV holds $LOCK ($(grep -c '==' "$LOCK") packages) and the harness; try: $VENV/bin/harness list algorithms"
