#!/usr/bin/env bash
# Planner breadth on trained Tool-Use models at 1000 episodes: N sampled plans per decision
# at evaluation instead of the presets' 1000, everything else as trained (the runs collected
# their data with N = 1000), 40 held-out episodes per task from two disjoint seed sets
# (1000000, the seeds of every eval40 file, and 2000000, episodes no run was evaluated on),
# one thread each. Override MODELS (the names below), TASKS, SEEDS, NS.
# Outputs: results/tool-use/num_samples/<model>_<task>_<seed>_n<N>.json (daf eval --json);
# python scripts/summarize_num_samples.py tabulates them.
set -euo pipefail
out=results/tool-use/num_samples
mkdir -p "$out"
declare -A path=(
  # the preset (tool-use-rnn): seed 0 as committed, seeds 1 and 2 re-run with the code of
  # acc5448 (the first runs' models were not kept)
  [preset-seed0]=results/tool-use/snapshots/daf/model_001000.pt
  [preset-seed1]=runs/tool-use/daf-seed1/checkpoints/model_001000.pt
  [preset-seed2]=runs/tool-use/daf-seed2/checkpoints/model_001000.pt
  # tool-use-rnn-probes: the preset plus 4 affordance probes per state (blue 0.82 at 1000)
  [probes-seed0]=runs/tool-use-probes/daf-seed0/checkpoints/model_001000.pt
  [probes-seed1]=runs/tool-use-probes/daf-seed1/checkpoints/model_001000.pt
  [probes-seed2]=runs/tool-use-probes/daf-seed2/checkpoints/model_001000.pt
  # tool-use-rnn-ensemble (3 members): seed 0 as committed, seeds 3-5 the extra seeds
  [ensemble-seed0]=results/tool-use-ensemble/snapshots/daf/model_001000.pt
  [ensemble-seed3]=runs/tool-use-ensemble-extra/daf-seed3/checkpoints/model_001000.pt
  [ensemble-seed4]=runs/tool-use-ensemble-extra/daf-seed4/checkpoints/model_001000.pt
  [ensemble-seed5]=runs/tool-use-ensemble-extra/daf-seed5/checkpoints/model_001000.pt
  # tool-use-rnn-probes-eval-3000 (daf experiment tool-use-eval-3000): the probes preset
  # trained again, evaluated by its loop with N = 3000; seeds 3-5 the extra seeds
  [probes-eval3000-seed0]=runs/tool-use-eval-3000/daf-probes-eval-3000-seed0/checkpoints/model_001000.pt
  [probes-eval3000-seed1]=runs/tool-use-eval-3000/daf-probes-eval-3000-seed1/checkpoints/model_001000.pt
  [probes-eval3000-seed2]=runs/tool-use-eval-3000/daf-probes-eval-3000-seed2/checkpoints/model_001000.pt
  [probes-eval3000-seed3]=runs/tool-use-eval-3000/daf-probes-eval-3000-seed3/checkpoints/model_001000.pt
  [probes-eval3000-seed4]=runs/tool-use-eval-3000/daf-probes-eval-3000-seed4/checkpoints/model_001000.pt
  [probes-eval3000-seed5]=runs/tool-use-eval-3000/daf-probes-eval-3000-seed5/checkpoints/model_001000.pt
)
for model in ${MODELS:-preset-seed0 preset-seed1 preset-seed2}; do
  for task in ${TASKS:-blue red}; do
    for seed in ${SEEDS:-1000000 2000000}; do
      for n in ${NS:-1000 3000}; do
        file="$out/${model}_${task}_${seed}_n${n}.json"
        [[ -s "$file" ]] && continue  # already measured
        daf eval --checkpoint "${path[$model]}" --tasks "$task" --episodes 40 --seed "$seed" \
          --num-samples "$n" --json --threads 1 > "$file.tmp"
        mv "$file.tmp" "$file"
      done
    done
  done
done
