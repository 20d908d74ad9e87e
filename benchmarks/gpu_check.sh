#!/usr/bin/env bash
# The GPU check of issue 13, ready to run on a machine with an NVIDIA GPU and PyPI:
#
#     bash benchmarks/gpu_check.sh
#
# Makes a venv ($GPU_CHECK_VENV, default $HARNESS_HOME/gpu-check-venv, ~/.cache/harness if unset)
# with `pip install -e .` and jax[cuda12] at the version of the jax that installed (PyPI only), then
# runs benchmarks/gpu_check.py: HIQL and RD-HRL updates/s at the paper configuration (batch 1024,
# 3x512) for 1 seed and seed groups of 10 and 50, and the wall time of a 50-seed smoke-budget grid,
# printed as one table beside the paper's Table 9 (A40: HIQL 257 it/s, RD-HRL 82 it/s). The
# measurements take a few minutes (under 10); the first install takes longer.
#
# CPU path (no GPU found by nvidia-smi, or GPU_CHECK_CPU=1): tiny sizes and no jax[cuda12].
# GPU_CHECK_PYTHON=/path/to/python uses that environment as it is instead of making the venv;
# PYTHON picks the interpreter for the venv (default python3.11, else python3; the project needs 3.11).
set -euo pipefail
cd "$(dirname "$0")/.."

if [[ -z "${GPU_CHECK_CPU:-}" ]] && ! nvidia-smi -L >/dev/null 2>&1; then
  echo "gpu_check: no NVIDIA GPU found (nvidia-smi -L); taking the CPU path" >&2
  GPU_CHECK_CPU=1
fi

py=${GPU_CHECK_PYTHON:-}
if [[ -z "$py" ]]; then
  venv=${GPU_CHECK_VENV:-${HARNESS_HOME:-$HOME/.cache/harness}/gpu-check-venv}
  "${PYTHON:-$(command -v python3.11 || command -v python3)}" -m venv "$venv"
  "$venv/bin/pip" install -q --upgrade pip
  "$venv/bin/pip" install -q -e .
  if [[ -z "${GPU_CHECK_CPU:-}" ]]; then
    jax_version=$("$venv/bin/python" -c 'import jax; print(jax.__version__)')
    "$venv/bin/pip" install -q "jax[cuda12]==$jax_version"
  fi
  py=$venv/bin/python
fi

if [[ -z "${GPU_CHECK_CPU:-}" ]]; then
  nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
  exec "$py" benchmarks/gpu_check.py
fi
exec "$py" benchmarks/gpu_check.py --cpu
