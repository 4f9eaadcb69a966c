"""How often a feasible walk reaches the stack goal when red is already on the target.

The privileged Tool-Use oracle executes the first ``--prefix`` steps of the stack skeleton
(4: grasp(tool), hook(cube1), grasp(cube1), place(target), i.e. the red task), then a
feasible walk (random skills filtered by the env's checker, as the learner explores) spends
the rest of the 15-step budget. Prints one line with the counts.

    python scripts/probe_stack_walks.py --episodes 40 --prefix 4
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from daf.agents.oracle import ToolUseOracle
from daf.envs.tool_use import ToolUseEnv
from daf.errors import run_script
from daf.planning.explore import FeasibleWalk


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--prefix", type=int, default=4)
    args = ap.parse_args()
    env = ToolUseEnv(task="stack", render_mode=None)
    reached = success = 0
    start = time.perf_counter()
    for seed in range(args.episodes):
        obs, info = env.reset(seed=seed)
        oracle = ToolUseOracle(seed=seed)
        oracle.reset(env, obs, info)
        walk = FeasibleWalk(env.library, np.random.default_rng(seed), env.is_feasible)
        done, k = False, 0
        while not done:
            if k < args.prefix:
                action = oracle.act(obs, info)
            else:
                action = walk(obs)
                action.pop("rejected")
            obs, _, terminated, truncated, info = env.step(action)
            k += 1
            reached += int(k == args.prefix and env.goal_reached("red"))
            done = terminated or truncated
        success += int(info["success"])
    print(f"episodes={args.episodes} prefix={args.prefix} red_on_target_after_prefix={reached} "
          f"stack_success={success} wall_s={time.perf_counter() - start:.0f}")
    env.close()


if __name__ == "__main__":
    run_script(main)
