"""Planner ablation, not kept in the library: MPC that never repeats a surprising step.

After each executed step the rest of the chosen plan is rescored from the observed next
state (as in ``probe_plan_consistency.py``). If it falls below ``--ratio`` times what the
model imagined (or the step was infeasible), the step (pi, theta) goes on a tabu list for
the rest of the episode, and later plans whose first step is the same skill with every
parameter within ``--radius`` of a tabu one (or goal candidates near a tabu goal attempt)
are not chosen. Greedy MPC on held-out episodes of one task, seeds 1000000.., the model's
own planner config; ``--ratio 0`` turns the tabu off (the plain planner, the same
random stream). ``--rejected-only`` puts only the steps the env rejected on the list;
``--scope state`` empties it after every feasible step, so a rejection is remembered only
while the world it was rejected in is unchanged (an infeasible attempt changes nothing);
``--radius 2`` covers the whole parameter box, i.e. the discrete skill.

    python scripts/ablate_surprise_tabu.py runs/tool-use/daf-seed1/checkpoints/model_001000.pt
    python scripts/ablate_surprise_tabu.py MODEL --task stack --episodes 20 \
        --rejected-only --scope state --radius 2
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from daf.errors import run_script
from daf.models.world_model import obs_array, obs_tensor
from daf.planning.shooting import Plan, ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.envs import make_env
from daf.training.evaluate import load_model

sys.path.insert(0, str(Path(__file__).parent))
from probe_plan_consistency import rest_of_plan  # noqa: E402  (a sibling script)


class TabuPlanner(ShootingPlanner):
    """Random shooting whose choice skips plans that start with a tabu step."""

    tabu: list[tuple[int, np.ndarray]]
    radius: float = 0.3

    def plan(self, obs: np.ndarray, goal: int, generator: torch.Generator) -> Plan:
        samples = self.sample(obs_tensor(obs).unsqueeze(0), goal, generator)
        n = samples.log_scores.shape[1]
        ranked = self._ranked(samples.log_scores).clone()  # (H, N); row i: i sampled steps
        for k, theta in self.tabu:
            th = torch.as_tensor(theta)
            if samples.skills.shape[1]:
                near = (samples.skills[:, 0] == k) & (
                    (samples.params[:, 0] - th).abs().max(dim=1).values <= self.radius)
                ranked[1:, near] = -float("inf")
            if k == goal:
                near_goal = (samples.goal_params[:, 0] - th).abs().max(dim=1).values <= self.radius
                ranked[0, near_goal] = -float("inf")
        end, row = divmod(int(torch.argmax(ranked.reshape(-1))), n)
        skills = (*samples.skills[row, :end].tolist(), goal)
        steps = torch.cat([samples.params[row, :end], samples.goal_params[row, end : end + 1]])
        return Plan(skill=int(skills[0]), params=steps[0].numpy().astype(np.float32),
                    skills=tuple(int(k) for k in skills),
                    score=float(samples.log_scores[end, row].exp()),
                    all_params=steps.numpy().astype(np.float32))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--task", default="blue")
    ap.add_argument("--ratio", type=float, default=0.8)
    ap.add_argument("--radius", type=float, default=0.3)
    ap.add_argument("--rejected-only", action="store_true",
                    help="only steps the env rejected go on the tabu list")
    ap.add_argument("--scope", choices=("episode", "state"), default="episode",
                    help="episode: tabu to the episode's end; state: until a feasible step")
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.model)
    model = load_model(policy)
    env = make_env(replace(policy.config.env, task=args.task))  # the run's features
    planner = TabuPlanner(model, env.library, policy.config.planner)
    planner.radius = args.radius
    gen = torch.Generator().manual_seed(1_000_000)
    goal = env.library.goal_skill(args.task)
    wins = entries = 0
    for j in range(args.episodes):
        obs, _ = env.reset(seed=1_000_000 + j)
        planner.tabu = []
        done = False
        while not done:
            x = obs_array(obs)
            plan = planner.plan(x, goal, gen)
            obs, _, terminated, truncated, info = env.step({"skill": plan.skill,
                                                            "params": plan.params})
            done = terminated or truncated
            if args.scope == "state" and info["feasible"]:
                planner.tabu = []
            if args.ratio > 0 and not done and len(plan.skills) > 1:
                surprised = not info["feasible"]
                if not surprised and not args.rejected_only:
                    imagined, observed = rest_of_plan(model, x, plan, obs_array(obs))
                    surprised = observed < args.ratio * imagined
                if surprised:
                    planner.tabu.append((plan.skill, plan.params.copy()))
                    entries += 1
        wins += bool(info["success"])
    print(f"{args.model} {args.task} ratio={args.ratio} radius={args.radius} "
          f"rejected_only={args.rejected_only} scope={args.scope}: "
          f"success {wins}/{args.episodes}, tabu entries {entries}")
    env.close()


if __name__ == "__main__":
    run_script(main)
