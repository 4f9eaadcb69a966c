"""How much of each skeleton step's parameter box works: random parameters, step by step.

The oracle plays the task's ground-truth skeleton. Before each of its steps the state is
saved and the step's skill is tried at parameters drawn uniformly from its box; a draw
counts as feasible when the env's checker accepts it and as progress when, executed, it has
the effect the skeleton needs there (the oracle's own progress check: the drawer open, the
mug held, at least 5 beans in the mug or in the coffee machine's hopper, the cube out of
its pipe, ...; for the last step before the goal skill, the goal itself). The state is
restored after each draw, then the oracle takes its step. Prints, per step, the shares
pooled over the seeds and their product: what a walk with the right skills and random
parameters can hope for if the steps were independent (the plan-skeleton baseline without
retries).

    python scripts/probe_skeleton_steps.py kitchen get-coffee --seeds 0 1 2 --draws 50
    python scripts/probe_skeleton_steps.py tool-use blue --seeds 0 1 2 --draws 50
    python scripts/probe_skeleton_steps.py tool-use stack --placement centred
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

import daf
from daf.agents.kitchen_oracle import KitchenOracle
from daf.agents.oracle import ToolUseOracle
from daf.errors import run_script
from daf.skills.tool_use import PLACEMENTS

ORACLES = {"tool-use": ToolUseOracle, "kitchen": KitchenOracle}


def probe_episode(env: Any, oracle: Any, seed: int, draws: int, rng: np.random.Generator,
                  feasible: np.ndarray, progress: np.ndarray) -> bool:
    """Probe every step of one oracle episode (counts add into ``feasible`` and
    ``progress``, one row per skeleton step); False if the oracle did not reach the goal."""
    obs, info = env.reset(seed=seed)
    oracle.reset(env, obs, info)
    lib, skeleton = env.library, oracle._skeleton  # noqa: SLF001 - a probe may look inside
    probed: set[int] = set()
    for _ in range(env.step_budget):
        k = oracle._k  # noqa: SLF001
        if k < len(skeleton) - 1 and k not in probed:  # the goal step has no parameters
            probed.add(k)
            skill = lib.index(skeleton[k])
            snap = env.save_state()
            for _ in range(draws):
                action = {"skill": skill, "params": rng.uniform(-1.0, 1.0, lib.max_params)}
                if env.is_feasible(action):
                    feasible[k] += 1
                    env.step(action)
                    # the step before the goal must bring the goal about (the oracle's own
                    # check of a place is only that the hand is empty)
                    last = k == len(skeleton) - 2
                    progress[k] += env.goal_reached(info["task"]) if last else oracle.progress(k)
                    env.restore_state(snap)
            env.discard_state(snap)
        obs, _, term, trunc, info = env.step(oracle.act(obs, info))
        if term or trunc:
            break
    return bool(env.goal_reached(info["task"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("domain", choices=sorted(ORACLES))
    ap.add_argument("task")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--draws", type=int, default=50, help="random parameter draws per step")
    ap.add_argument("--placement", choices=PLACEMENTS,
                    help="Tool-Use only: the env's placement option (default: the env's)")
    args = ap.parse_args()
    if args.placement is not None and args.domain != "tool-use":
        raise SystemExit("--placement is a Tool-Use option; drop it for kitchen")
    kwargs = {} if args.placement is None else {"placement": args.placement}
    env = daf.make(args.domain, task=args.task, render_mode=None, **kwargs)
    if args.task not in env.skeletons:
        raise SystemExit(f"task {args.task!r} has no skeleton; allowed: "
                         f"{', '.join(sorted(env.skeletons))}")
    skeleton = env.skeletons[args.task]
    feasible = np.zeros(len(skeleton))
    progress = np.zeros(len(skeleton))
    rng = np.random.default_rng(0)
    solved = 0
    for seed in args.seeds:
        solved += probe_episode(env, ORACLES[args.domain](seed=seed), seed, args.draws, rng,
                                feasible, progress)
    n = args.draws * len(args.seeds)
    where = "" if args.placement is None else f", placement {args.placement}"
    print(f"{args.domain} {args.task}{where}: {args.draws} random draws per step, seeds "
          f"{args.seeds} (the oracle reached the goal in {solved} of {len(args.seeds)})")
    product = 1.0
    for k, name in enumerate(skeleton[:-1]):
        share = progress[k] / n
        product *= share
        print(f"  {k + 1}. {name:24s} feasible {feasible[k] / n:.2f}, progress {share:.2f}")
    print(f"  product of the progress shares: {product:.2g}")
    env.close()


if __name__ == "__main__":
    run_script(main)
