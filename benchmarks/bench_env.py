"""Speed of the Tool-Use env on this machine: feasibility queries, skill executions, episodes.

    python benchmarks/bench_env.py --episodes 20 --out results/bench/env.json

Medians over the run. Feasibility queries are uniformly random actions asked at the states an
oracle episode passes through (so both cheap precondition failures and full motion-planning
queries appear); "planned" queries are those whose precondition held, so collision checks
and motion planning ran; "oracle actions" are the feasible skills the oracle executes (a
full plan: every pose, segment and approach path checked).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

import daf
from daf.agents.oracle import ToolUseOracle
from daf.baselines.plan_skeleton import PlanSkeletonAgent
from daf.errors import run_script
from daf.rollout import run_episodes
from daf.skills.tool_use import SKELETONS


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--out", type=Path, default=Path("results/bench/env.json"))
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    out: dict[str, object] = {"machine": platform.processor() or platform.machine(),
                              "episodes_per_task": args.episodes}

    env = daf.make("tool-use", task="red")
    lib = env.library
    query_all, query_planned, query_chosen, executions = [], [], [], []
    for task in ("red", "blue", "stack"):
        oracle = ToolUseOracle(seed=0)
        for ep in range(args.episodes):
            obs, info = env.reset(seed=1000 + ep, options={"task": task})
            oracle.reset(env, obs, info)
            done = False
            while not done:
                for _ in range(20):  # random queries at this state
                    a = {"skill": int(rng.integers(lib.num_skills)),
                         "params": rng.uniform(-1, 1, lib.max_params).astype(np.float32)}
                    spec = lib.skills[a["skill"]]
                    pre = (env.held is None) == (spec.skill_type == "grasp")
                    t0 = time.perf_counter()
                    env.is_feasible(a)
                    dt = time.perf_counter() - t0
                    query_all.append(dt)
                    if pre and not spec.is_goal and spec.skill_type in ("grasp", "place") or (
                        spec.skill_type in ("hook", "poke") and env.held == "tool"):
                        query_planned.append(dt)
                action = oracle.act(obs, info)
                t0 = time.perf_counter()
                feasible = env.is_feasible(action)
                t1 = time.perf_counter()
                obs, _, term, trunc, info = env.step(action)  # executes the cached plan
                t2 = time.perf_counter()
                if feasible and not lib.skills[action["skill"]].is_goal:
                    executions.append(t2 - t1)
                    query_chosen.append(t1 - t0)
                done = term or trunc
    out["feasibility_query_ms"] = {"median": 1e3 * float(np.median(query_all)),
                                   "p90": 1e3 * float(np.percentile(query_all, 90)),
                                   "count": len(query_all)}
    out["feasibility_query_planned_ms"] = {
        "median": 1e3 * float(np.median(query_planned)),
        "p90": 1e3 * float(np.percentile(query_planned, 90)), "count": len(query_planned)}
    out["feasibility_query_oracle_actions_ms"] = {
        "median": 1e3 * float(np.median(query_chosen)),
        "p90": 1e3 * float(np.percentile(query_chosen, 90)), "count": len(query_chosen)}
    out["skill_execution_ms"] = {"median": 1e3 * float(np.median(executions)),
                                 "p90": 1e3 * float(np.percentile(executions, 90)),
                                 "count": len(executions)}
    out["rrt_connect_calls"] = env.planner.rrt_calls

    for task in ("red", "blue", "stack"):
        s = run_episodes(env, ToolUseOracle(seed=1), args.episodes, seed=2000,
                         task=task)
        out[f"oracle_episode_s_{task}"] = s.median_episode_seconds
        out[f"oracle_success_{task}"] = s.success_rate
        s = run_episodes(env, PlanSkeletonAgent(SKELETONS, seed=1), 5 * args.episodes,
                         seed=3000, task=task)
        out[f"plan_skeleton_episode_s_{task}"] = s.median_episode_seconds
    env.close()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    run_script(main)
