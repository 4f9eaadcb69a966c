"""What the learned planner does in held-out blue episodes: the plans it chose, and why it failed.

Runs greedy MPC (the model's own planner config, no exploration) on the evaluation seeds
1000000.. of the blue task and prints, per episode, each executed step with the whole plan
it came from and its predicted completion probability, then a class: success, no-tool (the
tool was never held), red-on-target (red was put on the target instead: the model took
red's goal state for blue's), not-poked (blue never left its pipe), not-held, not-placed.

    python scripts/probe_blue_failures.py runs/tool-use/daf-seed0/checkpoints/model_001000.pt
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import torch

from daf.envs.tool_use import ToolUseEnv
from daf.errors import run_script
from daf.models.world_model import obs_array
from daf.planning.shooting import ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.evaluate import load_model

PIPE_EXIT_X = 0.06  # cube2 is out of its pipe once its x is below this


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--quiet", action="store_true", help="print only the classes")
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.model)
    model = load_model(policy)
    env = ToolUseEnv(task="blue", render_mode=None)
    lib = env.library
    planner = ShootingPlanner(model, lib, policy.config.planner)
    gen = torch.Generator().manual_seed(1_000_000)
    goal = lib.goal_skill("blue")
    classes: Counter[str] = Counter()
    for j in range(args.episodes):
        obs, info = env.reset(seed=1_000_000 + j)
        steps, poked, tool, held, red = [], False, False, False, False
        done = False
        while not done:
            plan = planner.plan(obs_array(obs), goal, gen)
            obs, _, terminated, truncated, info = env.step({"skill": plan.skill,
                                                            "params": plan.params})
            done = terminated or truncated
            poked |= env.poses()["cube2"][0][0] < PIPE_EXIT_X
            tool |= env.held == "tool"
            held |= env.held == "cube2"
            red |= env.goal_reached("red")
            names = ",".join(lib.skills[k].name for k in plan.skills)
            mark = "" if info["feasible"] else " (infeasible)"
            steps.append(f"{lib.skills[plan.skill].name}{mark} p={plan.score:.2f} [{names}]")
        kind = ("success" if info["success"] else "no-tool" if not tool
                else "red-on-target" if red and not poked else "not-poked" if not poked
                else "not-held" if not held else "not-placed")
        classes[kind] += 1
        if not args.quiet:
            print(f"episode {j}: {kind}\n  " + "\n  ".join(steps))
    print(f"{args.model}: {args.episodes} blue episodes: "
          + ", ".join(f"{k} {v}" for k, v in classes.most_common()))
    env.close()


if __name__ == "__main__":
    run_script(main)
