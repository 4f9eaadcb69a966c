"""Does the model prefer the oracle's way to the goal over what its planner chooses?

The Kitchen oracle plays held-out episodes of a task (seeds 1000000..; get-coffee by
default). Before each of its steps t, from the observation o_t:

- the oracle's remaining steps (skills and parameters, as executed) then the goal skill g
  are scored by the model: C_oracle = prod_j sigmoid f_A along the imagined rollout from
  f_enc(o_t), and every step's own a_j is kept;
- the planner (the checkpoint's own config, N plans of horizon H) samples its plans: how
  many of them open with the oracle's remaining skeleton (skills only), the best C among
  those (their own random parameters), and the plan it would choose from those very
  samples (skills and C).

If C_oracle ranks above the chosen plan the model knows the way and the search misses it
(too few plans open with the skeleton, or their parameters are off); if it ranks below,
the model itself believes in another plan. A remaining skeleton longer than H - 1 is not
sampled (count -). Prints a line per decision and, per step of the skeleton, medians.

    python scripts/probe_oracle_plans.py \
        runs/kitchen-pixels-high/NAME-seed0/checkpoints/model_001500.pt --episodes 5
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch

from daf.agents.kitchen_oracle import KitchenOracle
from daf.errors import run_script
from daf.models.world_model import obs_array, obs_tensor
from daf.planning.shooting import PlanSamples, ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.envs import make_env
from daf.training.evaluate import load_model


@torch.inference_mode()
def step_affordances(planner: ShootingPlanner, obs: np.ndarray, skills: list[int],
                     params: list[np.ndarray]) -> list[float]:
    """sigmoid f_A of each given step at the state rolled from f_enc(obs) through the steps
    before it (:meth:`ShootingPlanner.history_state`)."""
    model, out = planner.model, []
    for i, (k, theta) in enumerate(zip(skills, params, strict=True)):
        z = model.latent(planner.history_state(obs, skills[:i], params[:i]))
        logit = model.affordance_logits(z, torch.tensor([k]),
                                        torch.as_tensor(theta, dtype=torch.float32)[None])
        out.append(float(torch.sigmoid(logit.float())))
    return out


def chosen_plan(planner: ShootingPlanner, samples: PlanSamples, goal: int
                ) -> tuple[tuple[int, ...], float]:
    """(skills, C) of the plan MPC takes from these samples: the best ranked candidate, as
    :meth:`ShootingPlanner.plan` picks it with the paper's selection (``selection="best"``,
    no refinement, no first-step filter; the probe refuses other configs)."""
    lengths = torch.arange(1, planner.cfg.horizon + 1, dtype=torch.float32)[:, None]
    ranked = samples.log_scores - planner.cfg.length_penalty * lengths  # (H, N)
    end, row = divmod(int(torch.argmax(ranked.reshape(-1))), ranked.shape[1])
    return ((*samples.skills[row, :end].tolist(), goal),
            float(samples.log_scores[end, row].exp()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1_000_000)
    ap.add_argument("--task", default="get-coffee")
    ap.add_argument("--out", type=Path, help="also write every decision as JSON")
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.model)
    if policy.config.method != "daf":
        raise SystemExit(f"{args.model} is a {policy.config.method!r} run; this probe "
                         "scores DAF's f_A (method 'daf')")
    cfg = policy.config.planner
    if cfg.selection != "best" or cfg.refine_iters or cfg.first_step_gain:
        raise SystemExit(f"{args.model}: this probe reads the chosen plan off the sampled "
                         "ones, as the paper's planner (planner.selection='best', "
                         "refine_iters=0, first_step_gain=0) chooses it")
    env = make_env(policy.config.env)
    lib = env.library
    planner = ShootingPlanner(load_model(policy), lib, cfg)
    gen = torch.Generator().manual_seed(args.seed)
    goal = lib.goal_skill(args.task)
    lp = cfg.length_penalty
    rows = []
    per_step: dict[str, list[tuple[float, float, bool]]] = defaultdict(list)
    print(f"{args.model}: the oracle on {args.episodes} {args.task} episodes; "
          f"planner N={cfg.num_samples} H={cfg.horizon} length penalty {lp}", flush=True)
    for j in range(args.episodes):
        obs, info = env.reset(seed=args.seed + j, options={"task": args.task})
        oracle = KitchenOracle(seed=args.seed + j)
        oracle.reset(env, obs, info)
        frames, actions, done = [], [], False
        while not done:
            frames.append(obs_array(obs))
            action = oracle.act(obs, info)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            actions.append((int(action["skill"]), np.asarray(action["params"], np.float32),
                            bool(info["feasible"])))
        success = bool(info["success"])
        print(f"episode {j} (seed {args.seed + j}): oracle "
              f"{'succeeded' if success else 'failed'} in {len(actions)} steps", flush=True)
        if not success:
            continue
        # the oracle's feasible steps from t on, then g (the episode ends once the goal
        # holds, before the oracle would take g; g's parameters: zeros)
        for t, x in enumerate(frames):
            rest = [(k, p) for k, p, ok in actions[t:] if ok and k != goal]
            if not rest:
                continue
            rest.append((goal, np.zeros_like(actions[0][1])))
            skills = [k for k, _ in rest]
            params = [p for _, p in rest]
            a = step_affordances(planner, x, skills, params)
            c_oracle = math.prod(a)
            skeleton = skills[:-1]
            # every plan drawn (no branch and bound), the hits and the choice from one draw
            samples = planner.sample(obs_tensor(x).unsqueeze(0), goal, gen)
            chosen_skills, chosen_c = chosen_plan(planner, samples, goal)
            ranked_chosen = math.log(max(chosen_c, 1e-30)) - lp * len(chosen_skills)
            ranked_oracle = math.log(max(c_oracle, 1e-30)) - lp * len(skills)
            hits, best_hit = None, float("nan")
            if len(skeleton) <= cfg.horizon - 1:
                want = torch.tensor(skeleton, dtype=torch.long)
                match = (samples.skills[:, : len(skeleton)] == want).all(dim=1)
                hits = int(match.sum())
                if hits:
                    best_hit = float(samples.log_scores[len(skeleton), match].max().exp())
            name = lib.skills[skills[0]].name
            better = ranked_oracle > ranked_chosen
            per_step[name].append((c_oracle, chosen_c, better))
            chosen = " ".join(lib.skills[k].name for k in chosen_skills)
            print(f"  t={t} {name:<26} C_oracle {c_oracle:.3g} (a: "
                  + " ".join(f"{v:.2f}" for v in a)
                  + f") | skeleton in {'-' if hits is None else hits}/{samples.skills.shape[0]}"
                  f" samples, best C {best_hit:.3g} | chosen C {chosen_c:.3g}: {chosen}",
                  flush=True)
            rows.append({"episode": j, "t": t, "oracle_skills": [lib.skills[k].name
                                                                 for k in skills],
                         "oracle_affordances": a, "c_oracle": c_oracle,
                         "skeleton_hits": hits, "best_hit": best_hit,
                         "chosen_skills": [lib.skills[k].name for k in chosen_skills],
                         "chosen_c": chosen_c, "oracle_ranks_higher": better})
    env.close()
    print("per oracle step (medians): C_oracle, chosen C, decisions where the oracle's "
          "plan ranks higher")
    for name, vals in per_step.items():
        print(f"  {name:<26} n={len(vals):>2}  C_oracle {statistics.median(v[0] for v in vals):.3g}"
              f"  chosen {statistics.median(v[1] for v in vals):.3g}"
              f"  oracle higher {sum(v[2] for v in vals)}/{len(vals)}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"model": str(args.model), "task": args.task,
                                        "decisions": rows}, indent=1) + "\n")


if __name__ == "__main__":
    run_script(main)
