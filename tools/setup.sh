#!/usr/bin/env bash
# Create .venv (once) and install the project with its test tools. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
# torch first, pinned: a bare "torch" requirement may pull a multi-GB CUDA build.
.venv/bin/python -m pip install -q "torch==2.13.*"
# ... and held there: an extra's dependency (torchvision, of the clients extra) may ask for a newer one.
.venv/bin/python -m pip install -q -c <(echo "torch==2.13.*") -e ".[test${EXTRAS:+,$EXTRAS}]"
