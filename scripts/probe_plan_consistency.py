"""Does the model, after a step, still believe in the rest of the plan it imagined?

Runs greedy MPC (the model's own planner config) on held-out blue episodes. At each
decision t the chosen plan p_t = (s_1, s_2, ..., g) has predicted completion C_t; its first
step s_1 has predicted affordance a_1, so in imagination the rest (s_2, ..., g) completes
from the state after s_1 with probability C_t / a_1. When s_1 was feasible, the rest of
p_t (same skills and parameters) is scored again from the *observed* next state: C_real.
For a consistent model C_real is about C_t / a_1; a model that imagines states it never
reaches (encoding o_{t+1} gives a different z than f_trans(z_t, s_1)) scores it lower, and
MPC then prefers a fresh plan that starts with the same kind of step again. Prints the
median of both per first skill.

    python scripts/probe_plan_consistency.py runs/tool-use/daf-seed1/checkpoints/model_001000.pt
"""

from __future__ import annotations

import argparse
import math
import statistics
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch
from torch.nn import functional as F

from daf.envs.tool_use import ToolUseEnv
from daf.errors import run_script
from daf.models import LatentModel
from daf.models.world_model import obs_array, obs_tensor
from daf.planning.shooting import Plan, ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.evaluate import load_model


@torch.inference_mode()
def rest_probability(model: LatentModel, obs: object, skills: tuple[int, ...],
                     params: object) -> float:
    """prod_j sigmoid(f_A) of the given steps rolled out from the encoding of ``obs``."""
    s = model.initial(model.encode(obs_tensor(obs).unsqueeze(0)))
    total = 0.0
    for k, theta in zip(skills, torch.as_tensor(params), strict=True):
        z = model.latent(s)
        pi, th = torch.tensor([k]), theta[None]
        total += float(F.logsigmoid(model.affordance_logits(z, pi, th)))
        s = model.transition(s, pi, th)
    return math.exp(total)


def rest_of_plan(model: LatentModel, before: np.ndarray, plan: Plan,
                 after: np.ndarray) -> tuple[float, float]:
    """(imagined, observed) probability that the rest of ``plan`` completes once its first
    step is done: C_t / a_1 with a_1 from the observation ``before`` the step, and the rest
    rolled out again from the observation ``after`` it."""
    assert plan.all_params is not None
    first = rest_probability(model, before, plan.skills[:1], plan.all_params[:1])
    observed = rest_probability(model, after, plan.skills[1:], plan.all_params[1:])
    return plan.score / max(first, 1e-9), observed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=20)
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.model)
    model = load_model(policy)
    env = ToolUseEnv(task="blue", render_mode=None)
    lib = env.library
    planner = ShootingPlanner(model, lib, policy.config.planner)
    gen = torch.Generator().manual_seed(1_000_000)
    goal = lib.goal_skill("blue")
    pairs: dict[str, list[tuple[float, float]]] = defaultdict(list)
    for j in range(args.episodes):
        obs, _ = env.reset(seed=1_000_000 + j)
        done = False
        while not done:
            x = obs_array(obs)
            plan = planner.plan(x, goal, gen)
            obs, _, terminated, truncated, info = env.step({"skill": plan.skill,
                                                            "params": plan.params})
            done = terminated or truncated
            if info["feasible"] and len(plan.skills) > 1 and not done:
                pairs[lib.skills[plan.skill].name].append(
                    rest_of_plan(model, x, plan, obs_array(obs)))
    print(f"{args.model}: {args.episodes} blue episodes; rest of the plan after a feasible "
          "first step, imagined C_t / a_1 vs rescored from the observed state (medians)")
    for kind, ps in sorted(pairs.items(), key=lambda kv: -len(kv[1])):
        imagined = statistics.median(p for p, _ in ps)
        real = statistics.median(r for _, r in ps)
        print(f"  {kind:<28} n={len(ps):>3}  imagined {imagined:.2f}  observed {real:.2f}")
    env.close()


if __name__ == "__main__":
    run_script(main)
