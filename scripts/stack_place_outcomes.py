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

from daf.envs import tool_use_scene as S
from daf.envs.tool_use import HELD_ORDER
from daf.errors import run_script
from daf.skills.tool_use import goal_holds
from daf.training.checkpoint import CheckpointError, load_checkpoint

HELD = 7 * len(S.MOVABLE) + 5
"""Where the held one-hot starts in ToolUseEnv's state (a pose of 7 per movable body, then
the gripper's 5 numbers)."""
TARGET = (np.array([*S.TARGET_CENTER, S.TARGET_HALF[2]]), np.array([0.0, 0.0, 0.0, 1.0]))
"""The target's fixed pose, as the env places it."""
BANDS = (0.0, 0.005, 0.01, 0.015, 0.02, 0.03, 0.05)
"""Edges of the offset bands (metres, max-norm of (dx, dy)) the outcomes are split by."""


def _world(row: np.ndarray) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], str | None]:
    """The poses and the held object of one state row, as ``goal_holds`` takes them."""
    poses = {name: (row[7 * k:7 * k + 3], row[7 * k + 3:7 * k + 7])
             for k, name in enumerate(S.MOVABLE)}
    poses["target"] = TARGET
    return poses, HELD_ORDER[int(np.argmax(row[HELD:HELD + len(HELD_ORDER)]))]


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
    red_goal = lib.skills[lib.index("on_target(cube1)")]
    stack_goal = lib.skills[lib.index("on_cube1_on_target(cube2)")]
    place = lib.index("place(cube1)")
    same_next = np.append(b["episode"][1:] == b["episode"][:-1], False)
    holding_blue = obs[:, HELD + HELD_ORDER.index("cube2")] > 0.5
    rows = [i for i in np.flatnonzero((b["skills"] == place) & (b["feasible"] > 0.5)
                                      & holding_blue & same_next)
            if goal_holds(red_goal, *_world(obs[i]))]
    outcomes: Counter[str] = Counter()
    bands: dict[int, Counter[str]] = {}
    seen: set[tuple[float, ...]] = set()
    for i in rows:
        after = _world(obs[i + 1])
        outcome = ("stacked" if goal_holds(stack_goal, *after) else
                   "blue_beside" if goal_holds(red_goal, *after) else "red_knocked_off")
        outcomes[outcome] += 1
        offset = lib.to_native(place, b["params"][i])[:2]
        key = tuple(np.round(np.concatenate([offset, _world(obs[i])[0]["cube1"][0]]),
                             4).tolist())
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
    run_script(main)
