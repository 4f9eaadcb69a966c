#!/usr/bin/env bash
# Planner ablations on one Kitchen pixel model (no retraining): 20 held-out get-coffee
# episodes per setting (seeds 1000000..), greedy MPC; the model is the big-beads pixel run
# at 1500 episodes (its own planner: get-coffee 0.05, its eval.csv). The parameter proposal
# needs a model file with f_theta fitted on the run's buffer:
#   python scripts/fit_param_proposal.py RUN/checkpoints/latest.pt --out PARAMS_MODEL
#   bash scripts/ablate_kitchen_pixels_planner.sh [MODEL] [PARAMS_MODEL] [OUT_DIR]
set -euo pipefail
run_dir=runs/kitchen-pixels-high/daf-archive-goals-state-decoder-hopeless-explore-afforded-big-beads-seed0
model=${1:-$run_dir/checkpoints/model_001500.pt}
params_model=${2:-runs/refit/big-beads-1500_params.pt}
out=${3:-results/kitchen-pixels-high/planner-ablations}
mkdir -p "$out"
run() {  # name, model, flags...
  local name=$1 m=$2; shift 2
  [ -s "$out/$name.json" ] && return 0
  daf eval --checkpoint "$m" --tasks get-coffee --episodes 20 --json "$@" > "$out/$name.json.tmp"
  mv "$out/$name.json.tmp" "$out/$name.json"
  echo "$name: $(tr -d '\n ' < "$out/$name.json")"
}
run gsi-false "$model" --goal-skills-inside False
run refine-2 "$model" --refine-iters 2
run samples-100 "$model" --num-samples 100
run samples-250 "$model" --num-samples 250
run samples-4000 "$model" --num-samples 4000
run medoid "$model" --selection medoid
run history-4 "$model" --history-steps 4
run param-proposal-0.5 "$params_model" --param-proposal 0.5
run param-proposal-1.0 "$params_model" --param-proposal 1.0
