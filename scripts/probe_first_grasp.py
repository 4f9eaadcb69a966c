"""Does the chosen first grasp of the hook hold it? Best plan against the medoid of the elites.

At the initial states of held-out blue episodes (seeds 1000000..), the model's planner (its
run's planner config, N = 1000, H = 9 for the presets) makes the first decision ``--draws``
times (planner generator seeds 0..draws-1) under each ``planner.selection`` compared
(``best``, the paper, and ``medoid`` at each ``--ratios`` value of
``planner.selection_min_ratio``, none with a bare ``--ratios``; ``--gain`` sets
``planner.first_step_gain`` for all). Where the decision opens with grasp(tool), the grasp
is executed in the env (reset to the episode's seed) and counted as holding the tool, and
as letting the hook poke where poke(cube2) is then afforded at any of the 64 fixed random
poke parameters of ``probe_grasp_belief.py`` (the env's checker). Prints one line per selection:
decisions, how many open with grasp(tool), how many of those hold the tool and how many
afford poke, and the mean predicted completion of the chosen plans.

    python scripts/probe_first_grasp.py src/daf/assets/tool_use_demo.pt --episodes 20
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import torch

from daf.envs.tool_use import ToolUseEnv
from daf.errors import run_script
from daf.models.world_model import obs_array
from daf.planning import ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.evaluate import load_model
from probe_grasp_belief import poke_params


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--draws", type=int, default=3, help="planner seeds per episode")
    ap.add_argument("--ratios", type=float, nargs="*", default=[0.5, 0.9],
                    help="planner.selection_min_ratio values of the medoid to compare")
    ap.add_argument("--gain", type=float, default=None,
                    help="planner.first_step_gain for every selection (default: the run's)")
    ap.add_argument("--seed", type=int, default=1_000_000, help="first held-out env seed")
    ap.add_argument("--out", type=Path, default=None, help="also write the counts as JSON")
    args = ap.parse_args()
    if not args.model.is_file():
        sys.exit(f"probe_first_grasp: no such model file: {args.model}")
    torch.set_num_threads(1)
    policy = load_policy(args.model)
    model = load_model(policy)
    env = ToolUseEnv(task="blue", render_mode=None)
    lib = env.library
    grasp, poke, goal = lib.index("grasp(tool)"), lib.index("poke(cube2)"), lib.goal_skill("blue")
    pokes = poke_params(env).numpy()
    base = policy.config.planner
    if args.gain is not None:
        base = replace(base, first_step_gain=args.gain)
    configs = {"best": replace(base, selection="best")}
    for r in args.ratios:
        configs[f"medoid@{r:g}"] = replace(base, selection="medoid", selection_min_ratio=r)
    planners = {name: ShootingPlanner(model, lib, cfg) for name, cfg in configs.items()}
    counts = {name: {"decisions": 0, "grasp_tool": 0, "held": 0, "poke_afforded": 0,
                     "mean_score": 0.0} for name in configs}
    for j in range(args.episodes):
        seed = args.seed + j
        obs, _ = env.reset(seed=seed)
        x = obs_array(obs)
        for name, planner in planners.items():
            c = counts[name]
            for d in range(args.draws):
                plan = planner.plan(x, goal, torch.Generator().manual_seed(d))
                c["decisions"] += 1
                c["mean_score"] += plan.score
                if plan.skill != grasp:
                    continue
                c["grasp_tool"] += 1
                env.reset(seed=seed)
                env.step({"skill": grasp, "params": plan.params})
                if env.held == "tool":
                    c["held"] += 1
                    c["poke_afforded"] += any(
                        env.is_feasible({"skill": poke, "params": t}) for t in pokes)
        print(f"episode {j + 1}/{args.episodes}", file=sys.stderr)
    env.close()
    for name, c in counts.items():
        c["mean_score"] = round(c["mean_score"] / max(1, c["decisions"]), 3)
        print(f"{name:>12}: {c['decisions']} decisions, {c['grasp_tool']} open with grasp(tool),"
              f" {c['held']} of those hold it, {c['poke_afforded']} afford poke(cube2); "
              f"mean predicted completion {c['mean_score']:.2f}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"model": str(args.model), "episodes": args.episodes,
                                        "draws": args.draws, "seed": args.seed,
                                        "first_step_gain": base.first_step_gain,
                                        "counts": counts}, indent=2) + "\n")


if __name__ == "__main__":
    run_script(main)
