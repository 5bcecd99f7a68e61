#!/usr/bin/env bash
# Set up and run the main job: a short MAJPPO training run on the paper's scenario
# (configs/train/quick.yaml), its evaluation table, and a replay file for the rerun viewer.
#   bash tools/run-main.sh [extra majppo train args, e.g. --set train.iterations=50]
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
out=runs/main
resume=()
if [ -f "$out/checkpoints/last.pt" ]; then resume=(--resume); fi   # an interrupted run goes on
.venv/bin/majppo train --config configs/train/quick.yaml --out "$out" --seed 1 "${resume[@]}" "$@"
.venv/bin/majppo eval --run "$out" --episodes 20 --seed 1000 --json "$out/eval.json"
.venv/bin/majppo replay --run "$out" --episodes 1 --seed 1000 --rrd "$out/replay.rrd"
echo "replay written: open it with  .venv/bin/rerun $out/replay.rrd"
