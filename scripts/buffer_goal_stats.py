"""In how many training episodes of each task each task's goal held, from a run's buffer.

Reads the goal labels of every step that a run with ``loop.goal_labels="every-step"``
records (``goals``: per row, whether the goal skill of each library task was afforded at
the row's observation), so it works for any observation, pixels included, where
``scripts/kitchen_exploration_stats.py`` needs the hand-defined features. Prints, per task
of the episodes, the number of episodes in the buffer and, for each goal, in how many of
them it held at some row (and in how many rows).

    python scripts/buffer_goal_stats.py \
        runs/kitchen-pixels/daf-archive-goals-seed0/checkpoints/latest.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from daf.errors import run_script
from daf.training.buffer import step_goal_labels
from daf.training.checkpoint import load_checkpoint


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    args = ap.parse_args()
    ckpt = load_checkpoint(args.checkpoint)
    b = ckpt.buffer
    goals = step_goal_labels(b)
    if goals is None:
        raise SystemExit(f"{args.checkpoint} holds no goal labels of every step "
                         "(loop.goal_labels='every-step')")
    tasks = list(ckpt.library.tasks)
    episode, task = b["episode"], b["task"]
    print(f"{args.checkpoint}: {len(np.unique(episode))} episodes, {len(episode)} rows")
    for t in np.unique(task):
        rows = task == t
        name = tasks[int(t)] if 0 <= int(t) < len(tasks) else "unknown"
        parts = []
        for g, goal in enumerate(tasks):
            held = rows & (goals[:, g] == 1)
            parts.append(f"{goal} goal held in {len(np.unique(episode[held]))} episodes "
                         f"({int(held.sum())} rows)")
        print(f"  {name} episodes: {len(np.unique(episode[rows]))}; " + "; ".join(parts))


if __name__ == "__main__":
    run_script(main)
