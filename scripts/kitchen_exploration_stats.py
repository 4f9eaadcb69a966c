"""How far the training episodes of a Kitchen run on the features got, from its replay buffer.

Counts the episodes in which, at some step, the mug held beans, the coffee machine's hopper
held at least 5 beans (enough to brew), the mug held coffee, and the mug held tea (the
bead counts of the hand-defined features, ``obs="state"``: 16 pose and gripper numbers,
then coffee, bean and tea counts for the mug, the coffee machine, the tea and the bean
dispensers). A run from pixels whose rows carry the env's state vector
(``model.decoder_target="state"``) is read from those. ``--before N`` counts only the
first N episodes of the run (to compare runs at the same budget; episodes evicted from
the buffer are not counted either way).

    python scripts/kitchen_exploration_stats.py \
        runs/kitchen-transfer/scratch-seed0/checkpoints/latest.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from daf.envs.kitchen import STATE_DIM, count_column
from daf.errors import run_script
from daf.training.buffer import row_states
from daf.training.checkpoint import load_checkpoint

COUNTS = {"beans_in_mug": ("mug", "bean", 1), "beans_in_machine": ("coffee_machine", "bean", 5),
          "coffee_in_mug": ("mug", "coffee", 1), "tea_in_mug": ("mug", "tea", 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("--before", type=int, default=None,
                    help="count only the run's episodes numbered below this")
    args = ap.parse_args()
    ckpt = load_checkpoint(args.checkpoint)
    b = ckpt.buffer
    obs = row_states(b, STATE_DIM)
    if obs is None:
        raise SystemExit(f"{args.checkpoint} is not a Kitchen run on the features (obs='state') "
                         "nor one that records the state (model.decoder_target='state')")
    episode = b["episode"]
    if args.before is not None:
        keep = episode < args.before
        obs, episode = obs[keep], episode[keep]
    counts = dict.fromkeys(COUNTS, 0)
    episodes = np.unique(episode)
    for e in episodes:
        rows = obs[episode == e]
        for key, (obj, kind, least) in COUNTS.items():
            column = count_column(obj, kind)
            counts[key] += bool((rows[:, column] >= least).any())
    print(f"{args.checkpoint}: {len(episodes)} episodes in the buffer; "
          + ", ".join(f"{k} {v}" for k, v in counts.items()))


if __name__ == "__main__":
    run_script(main)
