"""Branch and bound against the full rollout on a trained model's own decisions.

Runs greedy MPC episodes of a model file on the evaluation seeds 1000000.. (planning with
the full rollout) and at every decision also plans with ``planner.bound`` on and off from
the same generator seed: counts the decisions whose chosen plans (skills, parameters,
score) and generator states afterwards agree, and the time ratio of the two.

    python scripts/check_bound_plans.py src/daf/assets/tool_use_demo.pt --episodes 3
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from daf.errors import run_script
from daf.models.world_model import obs_array
from daf.planning.methods import make_planner
from daf.planning.policy import PlannerPolicy
from daf.training.checkpoint import load_policy
from daf.training.envs import make_env
from daf.training.evaluate import load_model


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=3)
    args = ap.parse_args()
    torch.set_num_threads(1)
    p = load_policy(args.model)
    env = make_env(p.config.env)
    lib = env.library
    model = load_model(p)
    on = make_planner(p.config.method, model, lib, replace(p.config.planner, bound=True))
    off = make_planner(p.config.method, model, lib, replace(p.config.planner, bound=False))
    act = PlannerPolicy(off, lib, torch.Generator().manual_seed(0))
    same = differ = 0
    t_on = t_off = 0.0
    for ep in range(args.episodes):
        obs, _ = env.reset(seed=1_000_000 + ep)
        done, k = False, 0
        while not done:
            goal = lib.goal_skill(lib.tasks[int(obs["task"])])
            x = obs_array(dict(obs))
            g1 = torch.Generator().manual_seed(100 * ep + k)
            g2 = torch.Generator().manual_seed(100 * ep + k)
            t0 = time.perf_counter()
            a = on.plan(x, goal, g1)
            t1 = time.perf_counter()
            b = off.plan(x, goal, g2)
            t_on, t_off = t_on + t1 - t0, t_off + time.perf_counter() - t1
            ok = (a.skills == b.skills and a.all_params is not None and b.all_params is not None
                  and np.allclose(a.all_params, b.all_params) and abs(a.score - b.score) < 1e-5
                  and torch.equal(g1.get_state(), g2.get_state()))
            same, differ = same + ok, differ + (not ok)
            if not ok:
                print(f"episode {ep} decision {k}: {a.skills} {a.score:.4f} (bound) vs "
                      f"{b.skills} {b.score:.4f}")
            action = act(obs)
            obs, _, terminated, truncated, _ = env.step(
                {"skill": action["skill"], "params": action["params"]})
            done, k = terminated or truncated, k + 1
    print(f"{args.model}: {same} decisions alike, {differ} differ; time with the bound / "
          f"without: {t_on / t_off:.2f}")
    env.close()


if __name__ == "__main__":
    run_script(main)
