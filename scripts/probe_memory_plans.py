"""Would the run's own successful skill sequences, offered to MPC as plans, be chosen and work?

From a full checkpoint's replay buffer (``checkpoints/latest.pt``; goal labels of every
step, ``loop.goal_labels="every-step"``) this takes every training episode in which the
task's goal held (``--before``: only episodes before that one) and its feasible executed
steps (skills and parameters, goal skills left out) up to the first row where the goal
held. Every suffix of such a sequence that fits in H - 1 steps is a candidate plan (then
g), and so is every suffix with the first 1..``--prefix`` steps of the plan the planner
chose in front of it. Greedy MPC of a model file (the run's own planner config and env)
then runs held-out episodes of the task (seeds 1000000..): at every decision the
candidates are scored by the model like the sampled plans (log C minus the length
penalty) and the best of both is executed. Prints every episode's skills, the successes
and at how many decisions a candidate from memory was chosen.

An experiment on the planner, beyond the paper: if the model knows the way but random
shooting misses it, plans that once worked should be chosen and work again.

    python scripts/probe_memory_plans.py \
        runs/kitchen-pixels-high/NAME-seed0/checkpoints/latest.pt \
        runs/kitchen-pixels-high/NAME-seed0/checkpoints/model_001500.pt
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import torch

from daf.errors import run_script
from daf.models.world_model import obs_array, obs_tensor
from daf.planning.shooting import ShootingPlanner
from daf.training.buffer import step_goal_labels
from daf.training.checkpoint import load_checkpoint, load_policy
from daf.training.envs import make_env
from daf.training.evaluate import load_model

Step = tuple[int, tuple[float, ...]]


def memory_suffixes(buffer: dict[str, np.ndarray], task: int, goal_skills: set[int],
                    max_len: int, before: int) -> tuple[int, list[tuple[Step, ...]]]:
    """(the successful sequences, their distinct suffixes of 1..``max_len`` steps)."""
    goals = step_goal_labels(buffer)
    if goals is None:
        raise SystemExit("the checkpoint's buffer holds no goal labels of every step "
                         "(loop.goal_labels='every-step')")
    episode, seqs = buffer["episode"], set()
    for e in np.unique(episode):
        if e >= before:
            continue
        rows = np.flatnonzero(episode == e)
        held = np.flatnonzero(goals[rows, task] == 1)
        if len(held) == 0 or held[0] == 0:
            continue
        seqs.add(tuple((int(buffer["skills"][q]), tuple(np.round(buffer["params"][q], 6)))
                       for q in rows[: held[0]]
                       if buffer["feasible"][q] == 1
                       and int(buffer["skills"][q]) not in goal_skills))
    suffixes = {s[i:] for s in seqs for i in range(len(s)) if len(s) - i <= max_len}
    return len(seqs), sorted(suffixes)


def as_tensors(plans: list[tuple[Step, ...]], h: int, p: int
               ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """skills ``(M, H - 1)``, params ``(M, H - 1, P)`` (zero-padded) and lengths ``(M,)``."""
    skills = torch.zeros(len(plans), h - 1, dtype=torch.long)
    params = torch.zeros(len(plans), h - 1, p)
    for m, plan in enumerate(plans):
        skills[m, : len(plan)] = torch.tensor([k for k, _ in plan])
        params[m, : len(plan)] = torch.tensor(np.array([t for _, t in plan], np.float32))
    return skills, params, torch.tensor([len(plan) for plan in plans])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("buffer", type=Path, help="a full checkpoint (latest.pt) with its buffer")
    ap.add_argument("model", type=Path, help="the model file that plans")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1_000_000)
    ap.add_argument("--task", default="get-coffee")
    ap.add_argument("--prefix", type=int, default=3)
    ap.add_argument("--before", type=int, default=10**9)
    args = ap.parse_args()
    torch.set_num_threads(1)
    buffer = load_checkpoint(args.buffer).buffer
    policy = load_policy(args.model)
    model = load_model(policy)
    env = make_env(policy.config.env)
    lib, cfg = env.library, policy.config.planner
    planner = ShootingPlanner(model, lib, cfg)
    goal = lib.goal_skill(args.task)
    h, p, lp = cfg.horizon, buffer["params"].shape[1], cfg.length_penalty
    n_seqs, suffixes = memory_suffixes(buffer, list(lib.tasks).index(args.task),
                                       {lib.goal_skill(t) for t in lib.tasks}, h - 1,
                                       args.before)
    print(f"{args.buffer}: {n_seqs} successful {args.task} sequences, {len(suffixes)} "
          f"suffixes of at most {h - 1} steps", flush=True)
    gen = torch.Generator().manual_seed(args.seed)
    wins = chosen = decisions = 0
    for j in range(args.episodes):
        obs, info = env.reset(seed=args.seed + j, options={"task": args.task})
        done, names = False, []
        while not done:
            x = obs_array(obs)
            plan = planner.plan(x, goal, gen)
            assert plan.all_params is not None
            action = {"skill": plan.skill, "params": plan.params}
            decisions += 1
            if suffixes:
                steps: list[Step] = [(k, tuple(t)) for k, t in
                                     zip(plan.skills[:-1], plan.all_params[:-1], strict=True)]
                cands = list(suffixes)
                for k in range(1, min(args.prefix, len(steps)) + 1):
                    cands += [tuple(steps[:k]) + s for s in suffixes if k + len(s) <= h - 1]
                skills, params, lens = as_tensors(cands, h, p)
                with torch.inference_mode():
                    z1 = model.encode(obs_tensor(x).unsqueeze(0))
                    log_c = planner.score(z1, skills, params, goal,
                                          torch.zeros(len(cands), h, p))  # (H, M)
                ranked = log_c[lens, torch.arange(len(cands))] - lp * (lens + 1).float()
                best = int(torch.argmax(ranked))
                if float(ranked[best]) > math.log(max(plan.score, 1e-30)) - lp * len(plan.skills):
                    chosen += 1
                    action = {"skill": int(skills[best, 0]), "params": params[best, 0].numpy()}
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            names.append(lib.skills[int(action["skill"])].name
                         + ("" if info["feasible"] else "(x)"))
        wins += bool(info["success"])
        print(f"episode {j}: {'success' if info['success'] else 'failure'}: "
              f"{' '.join(names)}", flush=True)
    env.close()
    print(f"{args.model}: {args.task} {wins}/{args.episodes} successes; a plan from memory "
          f"chosen at {chosen} of {decisions} decisions")


if __name__ == "__main__":
    run_script(main)
