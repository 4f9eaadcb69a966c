"""How far the training episodes of the stack task got, read from a run's replay buffer.

Counts, over the stack-task episodes in the checkpoint's buffer, those in which red was on
the target at some step, those in which additionally cube2 was out of its pipe, and those in
which cube2 was held while red was on the target (state layout of ToolUseEnv: tool, cube1,
cube2 poses of 7 numbers each, gripper pose of 5, then the held one-hot none/tool/cube1/cube2).

    python scripts/stack_exploration_stats.py runs/stack-v1/daf-seed0/checkpoints/latest.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from daf.envs.tool_use_scene import TARGET_CENTER, TARGET_HALF
from daf.training.checkpoint import load_checkpoint

CUBE1, CUBE2, HELD_CUBE2 = slice(7, 10), slice(14, 17), 29


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    args = ap.parse_args()
    ckpt = load_checkpoint(args.checkpoint)
    b = ckpt.buffer
    obs = b["frames"][b["frame_index"]]
    stack = ckpt.library.task_index("stack")
    c1, c2 = obs[:, CUBE1], obs[:, CUBE2]
    red_on = ((np.abs(c1[:, 0] - TARGET_CENTER[0]) < TARGET_HALF[0])
              & (np.abs(c1[:, 1] - TARGET_CENTER[1]) < TARGET_HALF[1]))
    episodes = np.unique(b["episode"][b["task"] == stack])
    counts = {"red_on_target": 0, "and_cube2_out": 0, "and_cube2_held": 0}
    for e in episodes:
        rows = b["episode"] == e
        red = red_on[rows]
        counts["red_on_target"] += bool(red.any())
        counts["and_cube2_out"] += bool((red & (c2[rows, 0] < 0.06)).any())
        counts["and_cube2_held"] += bool((red & (obs[rows, HELD_CUBE2] > 0.5)).any())
    print(f"{args.checkpoint}: {len(episodes)} stack episodes in the buffer; " +
          ", ".join(f"{k} {v}" for k, v in counts.items()))


if __name__ == "__main__":
    main()
