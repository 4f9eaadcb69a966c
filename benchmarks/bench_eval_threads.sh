#!/usr/bin/env bash
# Two `daf eval` processes side by side, with torch's default threads (one per core) and
# with --threads 1, alternated twice; prints the wall time of each pair. Run it on a busy
# machine (beside training runs) to see what oversubscribed threads cost there.
#   bash benchmarks/bench_eval_threads.sh > results/bench/eval_threads.txt
set -euo pipefail
model=${1:-src/daf/assets/tool_use_demo.pt}
echo "two daf eval processes at once, $model, --tasks red --episodes 4; $(nproc) cores"
for round in 1 2; do
  for threads in default 1; do
    flag=()
    [[ $threads == 1 ]] && flag=(--threads 1)
    start=$(date +%s.%N)
    daf eval --checkpoint "$model" --tasks red --episodes 4 --json "${flag[@]}" > /dev/null 2>&1 &
    daf eval --checkpoint "$model" --tasks red --episodes 4 --json "${flag[@]}" > /dev/null 2>&1
    wait
    end=$(date +%s.%N)
    printf 'round %d, threads %s: %.1f s\n' "$round" "$threads" "$(echo "$end - $start" | bc)"
  done
done
