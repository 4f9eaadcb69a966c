"""What drawing theta from the learned f_theta costs per planning decision.

On one trained model with a parameter proposal (a file written by
``scripts/fit_param_proposal.py`` or a ``*-params`` run's snapshot), decisions from the
start states of a task's episodes are timed with ``planner.param_proposal`` = 0 (uniform
theta, the paper) and = SHARE, interleaved decision by decision in one process so that both
see the same machine load; the median of each and the median of the per-pair ratios are
written to ``results/bench/param_proposal.json``. The default planner otherwise (branch and
bound on, N and H of the run).

    python benchmarks/bench_param_proposal.py runs/refit/progress-seed2_1500_params.pt \\
        --task stack --decisions 40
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
    ap.add_argument("--task", default="stack")
    ap.add_argument("--share", type=float, default=0.9)
    ap.add_argument("--decisions", type=int, default=40)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("results/bench/param_proposal.json"))
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    policy = load_policy(args.model)
    if not policy.config.model.param_bins:
        raise SystemExit(f"{args.model} has no parameter proposal (model.param_bins = 0)")
    model = load_model(policy)
    env = make_env(replace(policy.config.env, task=args.task))
    goal = env.library.goal_skill(args.task)
    planners = {share: ShootingPlanner(model, env.library,
                                       replace(policy.config.planner, param_proposal=share))
                for share in (0.0, args.share)}
    times = paired_decision_times(env, goal, planners, args.decisions)
    env.close()
    base, drawn = times[0.0], times[args.share]
    ratios = [b / a for a, b in zip(base, drawn, strict=True)]
    out = {
        "model": str(args.model), "task": args.task, "decisions": args.decisions,
        "threads": args.threads, "num_samples": policy.config.planner.num_samples,
        "horizon": policy.config.planner.horizon, "bins": policy.config.model.param_bins,
        "uniform_ms_median": 1e3 * statistics.median(base),
        f"share_{args.share}_ms_median": 1e3 * statistics.median(drawn),
        "ratio_median": statistics.median(ratios),
        "ratio_p10_p90": [float(np.percentile(ratios, 10)), float(np.percentile(ratios, 90))],
        "machine": platform.processor() or platform.machine(),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out))


if __name__ == "__main__":
    run_script(main)
