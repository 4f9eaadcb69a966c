"""What the training episodes' stacking attempts did, read from a run's replay buffer.

Every feasible ``place(cube1)`` in the buffer that was taken while red rested on the target
and cube2 was held (in an episode of any task) is one attempt to stack. The state after it
classifies the attempt: ``stacked`` (cube2 resting on cube1 with cube1 still on the target),
``red_knocked_off`` (cube1 no longer on the target), or ``blue_beside`` (cube1 still on the
target, cube2 not on it). Prints the counts, the distinct attempts (a replayed archive path
repeats its steps; ``distinct`` counts each state and offset once), and how stacking
depends on the offset from cube1's centre (the native (dx, dy) in metres, max-norm).

    python scripts/stack_place_outcomes.py \\
        runs/stack-goals/daf-archive-ensemble-seed2/checkpoints/latest.pt
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np

from daf.envs.tool_use_scene import CUBE1_HALF, CUBE2_HALF, TARGET_CENTER, TARGET_HALF
from daf.training.checkpoint import CheckpointError, load_checkpoint

CUBE1, CUBE2, HELD_CUBE2 = slice(7, 10), slice(14, 17), 29
"""Cube positions and the held-cube2 flag in ToolUseEnv's state layout."""
BANDS = (0.0, 0.005, 0.01, 0.015, 0.02, 0.03, 0.05)
"""Edges of the offset bands (metres, max-norm of (dx, dy)) the outcomes are split by."""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    args = ap.parse_args()
    try:
        ckpt = load_checkpoint(args.checkpoint)
    except CheckpointError as err:
        raise SystemExit(f"stack_place_outcomes: {err}") from None
    b, lib = ckpt.buffer, ckpt.library
    obs = b["frames"][b["frame_index"]]
    c1, c2 = obs[:, CUBE1], obs[:, CUBE2]
    target_top = 2 * TARGET_HALF[2]
    red_on = ((np.abs(c1[:, 0] - TARGET_CENTER[0]) < TARGET_HALF[0])
              & (np.abs(c1[:, 1] - TARGET_CENTER[1]) < TARGET_HALF[1])
              & (np.abs(c1[:, 2] - CUBE1_HALF[2] - target_top) < 0.008))
    on_red = ((np.abs(c2[:, 0] - c1[:, 0]) < CUBE1_HALF[0])
              & (np.abs(c2[:, 1] - c1[:, 1]) < CUBE1_HALF[1])
              & (np.abs(c2[:, 2] - CUBE2_HALF[2] - (c1[:, 2] + CUBE1_HALF[2])) < 0.008))
    place = lib.index("place(cube1)")
    same_next = np.append(b["episode"][1:] == b["episode"][:-1], False)
    rows = np.flatnonzero((b["skills"] == place) & (b["feasible"] > 0.5) & red_on
                          & (obs[:, HELD_CUBE2] > 0.5) & same_next)
    outcomes: Counter[str] = Counter()
    bands: dict[int, Counter[str]] = {}
    seen: set[tuple[float, ...]] = set()
    for i in rows:
        j = i + 1
        outcome = ("stacked" if red_on[j] and on_red[j] else
                   "red_knocked_off" if not red_on[j] else "blue_beside")
        outcomes[outcome] += 1
        offset = lib.to_native(place, b["params"][i])[:2]
        key = tuple(np.round(np.concatenate([offset, c1[i]]), 4).tolist())
        if key in seen:
            continue
        seen.add(key)
        outcomes["distinct"] += 1
        band = int(np.searchsorted(BANDS, float(np.abs(offset).max()), side="right")) - 1
        bands.setdefault(band, Counter())[outcome] += 1
    print(f"{args.checkpoint}: {len(rows)} place(cube1) with red on the target and cube2 "
          f"held; " + ", ".join(f"{k} {outcomes[k]}" for k in
                                ("stacked", "red_knocked_off", "blue_beside", "distinct")))
    for band in sorted(bands):
        hi = BANDS[band + 1] if band + 1 < len(BANDS) else float("inf")
        c = bands[band]
        print(f"  distinct, offset {BANDS[band]:.3f}-{hi:.3f} m: " +
              ", ".join(f"{k} {c[k]}" for k in ("stacked", "red_knocked_off", "blue_beside")))


if __name__ == "__main__":
    main()
