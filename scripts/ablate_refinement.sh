#!/usr/bin/env bash
# Planner ablation on fixed models: random shooting (the paper's planner, refine_iters=0)
# against two rounds of elite perturbation of the plan parameters (refine_iters=2), on the
# 1000-episode snapshots of the tool-use DAF runs (runs/tool-use-v1/daf-seed<k>, written by
# `daf experiment tool-use --methods daf`). Outputs: results/tool-use-v1/planner_ablation/.
set -euo pipefail
out=results/tool-use-v1/planner_ablation
mkdir -p "$out"
for seed in ${SEEDS:-0 1 2}; do
  for r in 0 2; do
    daf eval --checkpoint "runs/tool-use-v1/daf-seed$seed/checkpoints/model_001000.pt" \
      --episodes 40 --refine-iters "$r" --json > "$out/daf-seed${seed}_refine${r}.json"
  done
done
