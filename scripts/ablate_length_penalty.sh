#!/usr/bin/env bash
# Planner ablation on fixed models: the per-step length penalty on log C (planner.length_penalty,
# the tool-use presets' 0.02) against larger ones, on the 1000-episode snapshots of the tool-use
# DAF runs (runs/tool-use/daf-seed<k>, written by `daf experiment tool-use --methods daf`).
# 40 held-out episodes per task; 0.02 is results/tool-use/eval40/. Outputs:
# results/tool-use/length_penalty/daf-seed<k>_lp<P>.json. PENALTIES and SEEDS select a subset.
set -euo pipefail
out=results/tool-use/length_penalty
mkdir -p "$out"
for seed in ${SEEDS:-0 1 2}; do
  for p in ${PENALTIES:-0.05 0.1 0.2}; do
    daf eval --checkpoint "runs/tool-use/daf-seed$seed/checkpoints/model_001000.pt" \
      --episodes 40 --length-penalty "$p" --json > "$out/daf-seed${seed}_lp${p}.json"
  done
done
