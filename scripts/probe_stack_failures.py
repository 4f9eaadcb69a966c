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
from pathlib import Path

import torch

from daf.envs.tool_use import HELD_ORDER
from daf.errors import run_script
from daf.training.evaluate import trace_episodes, write_classes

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
    traces = trace_episodes(args.model, args.episodes, args.seed, task="stack")
    write_classes(args.model, traces, classify, args.out)


if __name__ == "__main__":
    run_script(main)
