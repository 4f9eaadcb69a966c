#!/usr/bin/env bash
# Planner breadth on fixed models: N = 4000 sampled plans instead of the preset's 1000, with
# the bfloat16 planner (the same decision cost as about 2000 float32 plans), on the
# 1000-episode snapshots of the tool-use DAF runs, 40 held-out episodes per task (the seeds
# of scripts/ablate_refinement.sh and scripts/ablate_precision.sh, which give N = 1000).
# Outputs: results/tool-use-v1/planner_ablation/daf-seed<k>_bf16_n4000.json.
set -euo pipefail
out=results/tool-use-v1/planner_ablation
mkdir -p "$out"
for seed in ${SEEDS:-0 1 2}; do
  daf eval --checkpoint "runs/tool-use-v1/daf-seed$seed/checkpoints/model_001000.pt" \
    --episodes 40 --precision bfloat16 --num-samples 4000 --json \
    > "$out/daf-seed${seed}_bf16_n4000.json"
done
