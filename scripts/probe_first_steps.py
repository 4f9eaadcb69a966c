"""What a Tool-Use model's first decision opens with, and what its first step is worth to it.

At the initial states of held-out blue episodes (seeds 1000000..), the planner (N = 1000,
H = 9) chooses a plan with and without ``planner.first_step_gain``; prints how many chosen
plans open with the same skill twice (in Tool-Use: two grasps of the hook) and, for those
chosen without the filter, the predicted completion C of the plan and C of the rest of it
without its first step, scored from the same state (what the filter compares).

    python scripts/probe_first_steps.py src/daf/assets/tool_use_demo.pt --episodes 30
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from daf.envs.tool_use import ToolUseEnv
from daf.errors import run_script
from daf.models.world_model import obs_array, obs_tensor
from daf.planning import PlannerConfig, ShootingPlanner
from daf.training.evaluate import load_model


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--gain", type=float, default=0.1, help="planner.first_step_gain to compare")
    args = ap.parse_args()
    torch.set_num_threads(1)
    model = load_model(args.model)
    env = ToolUseEnv(task="blue", render_mode=None)
    lib, names = env.library, env.library.names
    goal = lib.goal_skill("blue")
    base = PlannerConfig(num_samples=1000, horizon=9, uniform_mix=0.1)
    for gain in (0.0, args.gain):
        planner = ShootingPlanner(model, lib, replace(base, first_step_gain=gain))
        repeated = 0
        for k in range(args.episodes):
            obs, _ = env.reset(seed=1_000_000 + k)
            x = obs_tensor(obs_array(obs)).unsqueeze(0)
            plan = planner.plan(obs_array(obs), goal, torch.Generator().manual_seed(k))
            if len(plan.skills) > 2 and plan.skills[0] == plan.skills[1]:
                repeated += 1
                if gain == 0.0:
                    samples = planner.sample(x, goal, torch.Generator().manual_seed(k))
                    ranked = planner._ranked(samples.log_scores)  # noqa: SLF001 - a probe
                    end, row = divmod(int(torch.argmax(ranked.reshape(-1))), ranked.shape[1])
                    tail = planner.tail_scores(x, goal, samples)[end, row].exp()
                    first = np.round(samples.params[row, 0, :2].numpy(), 2).tolist()
                    print(f"  episode {k}: C {plan.score:.2f}, without the first step "
                          f"{float(tail):.2f}; {[names[s] for s in plan.skills]}, first "
                          f"grasp at (x, y) = {first}")
        print(f"{args.model}, first_step_gain {gain}: {repeated} of {args.episodes} first "
              f"decisions open with the same skill twice")
    env.close()


if __name__ == "__main__":
    run_script(main)
