#!/usr/bin/env bash
# Planner arithmetic on fixed models: the float32 planner against the bfloat16-autocast one,
# on the 1000-episode snapshots of the tool-use DAF runs (runs/tool-use-v1/daf-seed<k>, written by
# `daf experiment tool-use --methods daf`), 40 held-out episodes per task, the same seeds as
# scripts/ablate_refinement.sh (whose refine0 files are the float32 results).
# Outputs: results/tool-use-v1/planner_ablation/daf-seed<k>_bf16.json.
set -euo pipefail
out=results/tool-use-v1/planner_ablation
mkdir -p "$out"
for seed in ${SEEDS:-0 1 2}; do
  daf eval --checkpoint "runs/tool-use-v1/daf-seed$seed/checkpoints/model_001000.pt" \
    --episodes 40 --precision bfloat16 --json > "$out/daf-seed${seed}_bf16.json"
done
