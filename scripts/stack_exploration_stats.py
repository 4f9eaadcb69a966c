"""How far the training episodes of the stack task got, read from a run's replay buffer.

Counts, over the stack-task episodes in the checkpoint's buffer (with ``--all-tasks`` also
over the blue ones), those in which red was on the target at some step, those in which
additionally cube2 was out of its pipe, those in which cube2 was held while red was on
the target, and those that stacked (the env's own stack-goal label, kept in the buffers of
runs with ``loop.goal_labels = "every-step"``; "-" for other runs); also how many
began with red already on the target (scripted starts, ``loop.scripted_start``). State
layout of ToolUseEnv: tool, cube1, cube2 poses of 7 numbers each, gripper pose of 5, then
the held one-hot none/tool/cube1/cube2 (relative features, if any, follow).

    python scripts/stack_exploration_stats.py runs/stack/daf-seed0/checkpoints/latest.pt --all-tasks
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from daf.envs.tool_use_scene import TARGET_CENTER, TARGET_HALF
from daf.errors import run_script
from daf.training.checkpoint import CheckpointError, load_checkpoint

CUBE1, CUBE2, HELD_CUBE2 = slice(7, 10), slice(14, 17), 29


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("--all-tasks", action="store_true",
                    help="also count the blue episodes (those chained behind red's goal)")
    args = ap.parse_args()
    try:
        ckpt = load_checkpoint(args.checkpoint)
    except CheckpointError as err:
        raise SystemExit(f"stack_exploration_stats: {err}") from None
    b = ckpt.buffer
    obs = b["frames"][b["frame_index"]]
    c1, c2 = obs[:, CUBE1], obs[:, CUBE2]
    red_on = ((np.abs(c1[:, 0] - TARGET_CENTER[0]) < TARGET_HALF[0])
              & (np.abs(c1[:, 1] - TARGET_CENTER[1]) < TARGET_HALF[1]))
    goals = b.get("goals")
    stacked = (None if goals is None or goals.shape[1] == 0
               else goals[:, ckpt.library.tasks.index("stack")] > 0.5)
    tasks = ["stack"] + (["blue"] if args.all_tasks else [])
    for task in tasks:
        episodes = np.unique(b["episode"][b["task"] == ckpt.library.task_index(task)])
        counts: dict[str, int | str] = {
            "red_on_target": 0, "and_cube2_out": 0, "and_cube2_held": 0,
            "and_stacked": 0 if stacked is not None else "-", "starting_with_red_on_target": 0}
        for e in episodes:
            rows = b["episode"] == e
            red = red_on[rows]
            found = {
                "red_on_target": red.any(),
                "and_cube2_out": (red & (c2[rows, 0] < 0.06)).any(),
                "and_cube2_held": (red & (obs[rows, HELD_CUBE2] > 0.5)).any(),
                "starting_with_red_on_target": red[0],
            }
            if stacked is not None:
                found["and_stacked"] = stacked[rows].any()
            for k, v in found.items():
                counts[k] = int(counts[k]) + int(bool(v))
        print(f"{args.checkpoint}: {len(episodes)} {task} episodes in the buffer; " +
              ", ".join(f"{k} {v}" for k, v in counts.items()))


if __name__ == "__main__":
    run_script(main)
