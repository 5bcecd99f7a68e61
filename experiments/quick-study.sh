#!/usr/bin/env bash
# The quick configuration's learning results (docs/results.md): configs/train/quick.yaml (MAJPPO) for 3 seeds under the paper's
# reward and the tracking variant, each evaluated on 100 fixed episodes, plus the learning curves.
#   bash experiments/quick-study.sh [RUNS_DIR=runs/study]    (about 15-20 min per run on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/study}
mkdir -p "$runs"
for variant in paper tracking; do
  for seed in 1 2 3; do
    out=$runs/quick-$variant-s$seed
    if [ ! -f "$out/eval100.json" ]; then
      resume=(); [ -f "$out/checkpoints/last.pt" ] && resume=(--resume)
      .venv/bin/majppo train --config configs/train/quick.yaml --out "$out" --seed "$seed" "${resume[@]}" \
        --set env.overrides="{reward: {variant: $variant}}" --no-progress
      .venv/bin/majppo eval --run "$out" --episodes 100 --seed 1000 --json "$out/eval100.json"
    fi
  done
  .venv/bin/python tools/plots.py "$runs"/quick-$variant-s* --out "$runs/plots-$variant"
done
.venv/bin/python tools/fly.py --policy scripted --episodes 100 --seed 1000 --json "$runs/scripted100.json"
