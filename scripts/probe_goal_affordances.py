"""What f_A believes of each task's goal skill on a run's own buffer states, by what held.

Groups the rows of a run's replay buffer by its goal labels of every step (the goal of one
task held there, or no task's goal) and prints, per group, the median and the mean of f_A
of every task's goal skill at f_enc of the row's observation (parameters 0). A goal never
reached in training has no positive label, so its f_A is tiny everywhere; where it is
least tiny decides which of the planner's (all hopeless) plans is chosen.

    python scripts/probe_goal_affordances.py \
        runs/kitchen-pixels/features-archive-goals-seed0/checkpoints/latest.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from daf.errors import run_script
from daf.models.world_model import obs_tensor
from daf.training.buffer import step_goal_labels
from daf.training.checkpoint import load_checkpoint
from daf.training.evaluate import load_model


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("--rows", type=int, default=2000, help="rows per group (the first ones)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    ckpt = load_checkpoint(args.checkpoint)
    b = ckpt.buffer
    goals = step_goal_labels(b)
    if goals is None:
        raise SystemExit(f"{args.checkpoint} holds no goal labels of every step "
                         "(loop.goal_labels='every-step')")
    lib = ckpt.library
    model = load_model(args.checkpoint)
    tasks = list(lib.tasks)
    frames = b["frames"] if "frames" in b else b["obs"]
    index = b["frame_index"] if "frames" in b else np.arange(len(goals))
    groups = {f"{t} goal held": goals[:, i] == 1 for i, t in enumerate(tasks)}
    groups["no goal held"] = (goals == 0).all(axis=1)
    print(f"{args.checkpoint}: {len(goals)} rows")
    with torch.inference_mode():
        for name, rows in groups.items():
            idx = np.flatnonzero(rows)[: args.rows]
            if len(idx) == 0:
                print(f"  {name}: no rows")
                continue
            z = torch.cat([model.encode(obs_tensor(frames[index[idx[i:i + 256]]]))
                           for i in range(0, len(idx), 256)])
            parts = []
            for t in tasks:
                g = lib.goal_skill(t)
                p = torch.sigmoid(model.affordance_logits(
                    z, torch.full((len(idx),), g), torch.zeros(len(idx), lib.max_params)))
                parts.append(f"f_A({lib.skills[g].name}) median {float(p.median()):.1e} "
                             f"mean {float(p.mean()):.1e}")
            print(f"  {name} ({len(idx)} rows): " + "; ".join(parts))


if __name__ == "__main__":
    run_script(main)
