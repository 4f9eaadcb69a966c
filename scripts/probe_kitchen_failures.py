"""Where the learned planner's held-out get-coffee episodes end: the furthest stage reached.

Runs greedy MPC (the checkpoint's own planner config and env, no exploration) on the
evaluation seeds 1000000.. of get-coffee (``--task``; a joint-setting run is probed on
get-coffee too), follows the Kitchen exploration cell after every step and classes each
episode by the furthest stage of the coffee chain it reached: success; coffee-not-fetched
(coffee in the mug, goal not tried or not afforded); no-coffee (5 or more beans in the
hopper, never coffee in the mug); hopper-not-filled (5 or more beans in the mug, never 5
in the hopper); mug-not-filled (the mug was held, never 5 beans in it); mug-not-held.
Prints, per episode, the class, the steps used and the skills executed (infeasible
attempts marked), then the counts.

    python scripts/probe_kitchen_failures.py \
        runs/kitchen-transfer/finetune-archive-goals-seed0/checkpoints/model_000300.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from daf.errors import run_script
from daf.training.evaluate import trace_episodes, write_classes

# positions in KitchenEnv.exploration_cell
HAND, BEANS_IN_MUG, HOPPER, COFFEE = 1, 4, 5, 6


def classify(cells: list[tuple[int, ...]], success: bool) -> str:
    if success:
        return "success"
    if any(c[COFFEE] >= 1 for c in cells):
        return "coffee-not-fetched"
    if any(c[HOPPER] == 2 for c in cells):
        return "no-coffee"
    if any(c[BEANS_IN_MUG] == 2 for c in cells):
        return "hopper-not-filled"
    if any(c[HAND] != 0 for c in cells):
        return "mug-not-filled"
    return "mug-not-held"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1_000_000)
    ap.add_argument("--task", default="get-coffee",
                    help="task of every episode (a joint-setting run draws one otherwise)")
    ap.add_argument("--out", type=Path, help="also write the classes and traces as JSON")
    args = ap.parse_args()
    torch.set_num_threads(1)
    traces = trace_episodes(args.model, args.episodes, args.seed, args.task)
    write_classes(args.model, traces, classify, args.out)


if __name__ == "__main__":
    run_script(main)
