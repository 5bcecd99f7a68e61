#!/usr/bin/env bash
# Set up and run the main job: MAJPPO trained on the mission configuration (configs/train/mission.yaml),
# its evaluation beside the scripted baseline on the 100 held-out episodes, and a replay file.
#   bash tools/run-main.sh      (an interrupted run resumes where it stopped when started again)
set -euo pipefail
cd "$(dirname "$0")/.."
EXTRAS=study bash tools/setup.sh
out=runs/main
.venv/bin/majppo study configs/study/main.yaml --out "$out" --jobs 1 --workers "$(nproc)" --results "$out" --progress
run="$out/main/majppo/seed_1"
.venv/bin/majppo replay --run "$run" --episodes 1 --seed 1000 --rrd "$out/replay.rrd"
echo "table: $out/main.md; replay: .venv/bin/rerun $out/replay.rrd"
