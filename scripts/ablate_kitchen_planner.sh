#!/usr/bin/env bash
# Planner ablations on one Kitchen model (no retraining): 40 held-out get-coffee episodes
# per setting, greedy MPC; the model is the fine-tuned get-coffee run with archive starts
# and the goal labels of every step at 300 episodes (its own planner: 0.225 on 40).
#   bash scripts/ablate_kitchen_planner.sh [MODEL] [OUT_DIR]
set -euo pipefail
model=${1:-runs/kitchen-transfer/finetune-archive-goals-seed0/checkpoints/model_000300.pt}
out=${2:-results/kitchen-transfer/planner-ablations}
mkdir -p "$out"
run() {  # name, flags...
  local name=$1; shift
  [ -s "$out/$name.json" ] && return 0
  daf eval --checkpoint "$model" --episodes 40 --json "$@" > "$out/$name.json.tmp"
  mv "$out/$name.json.tmp" "$out/$name.json"
  echo "$name: $(cat "$out/$name.json" | tr -d '\n ')"
}
run default
run no-goal-skills-inside --goal-skills-inside False
run medoid --selection medoid
run first-step-gain-0.05 --first-step-gain 0.05
run samples-4000 --num-samples 4000
run refine-2 --refine-iters 2
