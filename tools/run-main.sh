#!/usr/bin/env bash
# Set up and run the main job: bash tools/run-main.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
mkdir -p runs
.venv/bin/python tools/crossval.py --json runs/crossval.json --plots runs/crossval-plots || true
