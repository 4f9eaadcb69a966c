"""Where stack fails: the learned blue planner started from the state with red on the target.

The privileged oracle executes the red task (grasp tool, hook, grasp, place on target) in the
stack env; then the learned model plans for blue's goal (and, once cube2 is held, for the
stack goal) for up to 8 steps. Prints how often cube2 was poked out of the pipe, held, and
stacked. With ``--oracle`` the oracle plays blue's skeleton instead (the reference: what
is physically possible from those states; the model file is still read).

    python scripts/probe_blue_after_red.py runs/stack-v1/daf-seed0/checkpoints/model_001500.pt
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from daf.agents.oracle import ToolUseOracle
from daf.envs.tool_use import ToolUseEnv
from daf.errors import run_script
from daf.models.world_model import obs_array
from daf.planning.shooting import ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.evaluate import load_model


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--oracle", action="store_true", help="the oracle plays blue's skeleton")
    ap.add_argument("--show", action="store_true", help="print every step of the learned plans")
    ap.add_argument("--no-goal-skills-inside", action="store_true",
                    help="planner.goal_skills_inside = False (no goal skill before a plan's end)")
    ap.add_argument("--first-step-gain", type=float, default=None,
                    help="override planner.first_step_gain")
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.model)
    model = load_model(policy)
    env = ToolUseEnv(task="stack", render_mode=None,  # the run's env options (features, ...)
                     **policy.config.env.kwargs)  # type: ignore[arg-type]
    cfg = policy.config.planner
    if args.no_goal_skills_inside:
        cfg = replace(cfg, goal_skills_inside=False)
    if args.first_step_gain is not None:
        cfg = replace(cfg, first_step_gain=args.first_step_gain)
    planner = ShootingPlanner(model, env.library, cfg)
    gen = torch.Generator().manual_seed(0)
    blue, stack = env.library.goal_skill("blue"), env.library.goal_skill("stack")
    started = poked = held = stacked = 0
    first_steps: Counter[str] = Counter()
    scores: list[float] = []
    start = time.perf_counter()
    for seed in range(args.episodes):
        obs, info = env.reset(seed=seed)
        # the red task inside the stack episode
        obs, info, red = ToolUseOracle(seed=seed).play(env, obs, info, "red", max_steps=7)
        if not red:
            continue
        started += 1
        was_poked = was_held = False
        if args.oracle:
            oracle = ToolUseOracle(seed=seed)
            oracle.reset(env, obs, info, task="blue")
        for _ in range(8):
            if args.oracle:
                action = oracle.act(obs, info)
            else:
                goal = stack if env.held == "cube2" else blue
                plan = planner.plan(obs_array(obs), goal, gen)
                action = {"skill": plan.skill, "params": plan.params}
                first_steps[env.library.skills[plan.skill].name] += 1
                scores.append(plan.score)
                if args.show:
                    names = ",".join(env.library.skills[k].name for k in plan.skills)
                    print(f"  episode {seed}: {env.library.skills[plan.skill].name} "
                          f"p={plan.score:.2f} [{names}]")
            obs, _, terminated, _, info = env.step(action)
            was_poked |= env.poses()["cube2"][0][0] < 0.06
            was_held |= env.held == "cube2"
            if terminated:
                break
        poked += was_poked
        held += was_held
        stacked += bool(info["success"])
    print(f"{args.model}: {started} episodes from red on target: cube2 poked out {poked}, "
          f"held {held}, stacked {stacked} ({time.perf_counter() - start:.0f} s)")
    if scores:
        steps = ", ".join(f"{name} {n}" for name, n in first_steps.most_common())
        print(f"  steps taken ({len(scores)}): {steps}; predicted completion of the chosen "
              f"plans: median {np.median(scores):.2f}, max {max(scores):.2f}")
    env.close()


if __name__ == "__main__":
    run_script(main)
