"""Where the learned planner's held-out stack episodes end: the furthest stage each reached.

Runs greedy MPC (the checkpoint's own planner config, no exploration) on the evaluation
seeds 1000000.. of the stack task, follows the Tool-Use exploration cell after every step
(what is held; red beyond the wall / across / on the target; blue in its pipe / out / on
the target / on red on the target) and classes each episode by how far it got:
success; red-not-on-target (red never reached the target); blue-not-out (red on the target,
blue never left its pipe); blue-not-held; blue-not-on-red (blue held, never stacked); with
"red-lost" when red was on the target once and is not at the end. Prints, per episode, the
class, the steps used and the skills executed (infeasible attempts marked), then the counts.

    python scripts/probe_stack_failures.py \
        runs/stack-goals/daf-archive-seed0/checkpoints/model_001200.pt
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

import torch

from daf.envs.tool_use import HELD_ORDER, ToolUseEnv
from daf.planning.methods import make_planner
from daf.planning.policy import PlannerPolicy
from daf.training.checkpoint import load_policy
from daf.training.evaluate import load_model

BLUE_HELD = HELD_ORDER.index("cube2")


def classify(cells: list[tuple[int, ...]], success: bool) -> str:
    red_on = [c[1] == 2 for c in cells]
    if success:
        return "success"
    if not any(red_on):
        return "red-not-on-target"
    lost = " red-lost" if not red_on[-1] else ""
    after = cells[red_on.index(True):]
    if not any(c[2] >= 1 for c in after):
        return "blue-not-out" + lost
    if not any(c[0] == BLUE_HELD for c in after):
        return "blue-not-held" + lost
    return "blue-not-on-red" + lost


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1_000_000)
    ap.add_argument("--out", type=Path, help="also write the classes and traces as JSON")
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.model)
    env = ToolUseEnv(task="stack", render_mode=None)
    lib = env.library
    planner = make_planner(policy.config.method, load_model(policy), lib, policy.config.planner)
    act = PlannerPolicy(planner, lib, torch.Generator().manual_seed(args.seed))
    classes: Counter[str] = Counter()
    episodes = []
    for j in range(args.episodes):
        obs, info = env.reset(seed=args.seed + j)
        cells, names, done = [env.exploration_cell()], [], False
        while not done:
            action = act(obs)
            obs, _, terminated, truncated, info = env.step(
                {"skill": action["skill"], "params": action["params"]})
            done = terminated or truncated
            cells.append(env.exploration_cell())
            names.append(lib.skills[int(action["skill"])].name
                         + ("" if info["feasible"] else "(x)"))
        kind = classify(cells, bool(info["success"]))
        classes[kind] += 1
        episodes.append({"seed": args.seed + j, "class": kind, "steps": len(names),
                         "skills": names})
        print(f"episode {j}: {kind}, {len(names)} steps: {' '.join(names)}", flush=True)
    print(f"{args.model}: {args.episodes} stack episodes: "
          + ", ".join(f"{k} {v}" for k, v in classes.most_common()))
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"model": str(args.model), "classes": dict(classes),
                                        "episodes": episodes}, indent=1) + "\n")
    env.close()


if __name__ == "__main__":
    main()
