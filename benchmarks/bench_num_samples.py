"""What a wider planner costs per decision: N sampled plans against the run's own N.

On one trained model (a checkpoint or model file of any DAF run),
decisions from the start states of a task's episodes are timed with the run's
``planner.num_samples`` and with each N of ``--num-samples``, interleaved decision by
decision in one process (``paired_decisions.py``) so that all see the same machine load; the
median of each and the median of the per-decision ratios to the run's N are written to
``results/bench/num_samples.json``. The planner is otherwise the run's (branch and bound on).

    python benchmarks/bench_num_samples.py \\
        runs/tool-use/daf-seed0/checkpoints/model_001000.pt \\
        --task blue --num-samples 3000 10000 --decisions 40
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from daf.errors import run_script
from daf.planning import ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.envs import make_env
from daf.training.evaluate import load_model
from paired_decisions import paired_decision_times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--task", default="blue")
    ap.add_argument("--num-samples", type=int, nargs="+", default=[3000])
    ap.add_argument("--decisions", type=int, default=40)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("results/bench/num_samples.json"))
    args = ap.parse_args()
    if min(args.num_samples) < 1 or args.decisions < 1:
        raise SystemExit("bench_num_samples: --num-samples and --decisions must be >= 1")
    torch.set_num_threads(args.threads)
    policy = load_policy(args.model)
    model = load_model(policy)
    env = make_env(replace(policy.config.env, task=args.task))
    goal = env.library.goal_skill(args.task)
    base_n = policy.config.planner.num_samples
    sizes = [base_n, *(n for n in args.num_samples if n != base_n)]
    planners = {n: ShootingPlanner(model, env.library,
                                   replace(policy.config.planner, num_samples=n))
                for n in sizes}
    times = paired_decision_times(env, goal, planners, args.decisions)
    env.close()
    out: dict[str, object] = {
        "model": str(args.model), "task": args.task, "decisions": args.decisions,
        "threads": args.threads, "horizon": policy.config.planner.horizon,
        "run_num_samples": base_n,
        "ms_median": {str(n): 1e3 * statistics.median(times[n]) for n in sizes},
    }
    ratios = {}
    for n in sizes[1:]:
        r = [b / a for a, b in zip(times[base_n], times[n], strict=True)]
        ratios[str(n)] = {"median": statistics.median(r),
                          "p10_p90": [float(np.percentile(r, 10)), float(np.percentile(r, 90))]}
    out["ratio_to_run_n"] = ratios
    out["machine"] = platform.processor() or platform.machine()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out))


if __name__ == "__main__":
    run_script(main)
