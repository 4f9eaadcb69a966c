"""Where a Kitchen run's training episodes lose the coffee chain, step by step, from its buffer.

The coffee chain ends with two steps whose outcome no affordance label shows: the pour of
a mug holding beans into the machine (the beans land in the hopper, or not) and the place
of the mug on the machine's platform once the hopper holds 5 beans (the mug's opening
under the spout, or not: coffee is released only then). For each, from the state vector
of every row (the hand-defined features of an ``obs="state"`` run, or the states recorded
by a run with ``model.decoder_target="state"``), this counts the attempts, the feasible
ones, and the ones whose next state shows the outcome; for each place under a tap, whether
the mug ended up in the tap's window (``daf.envs.kitchen.mug_under_tap``, what the env's
dispensers ask) and whether that tap then filled it.
Place under the tea and bean taps is counted too, for comparison: those windows are
learned once the goal or the exploration has been rewarded by their beads.

The last row of an episode has no next state and is not counted. ``--from``/``--before``
count only the run's episodes in that range.

    python scripts/kitchen_chain_stats.py \
        runs/kitchen-pixels-high/daf-archive-goals-state-decoder-hopeless-explore-seed0/checkpoints/latest.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from daf.envs.kitchen import (
    MIN_BEANS,
    MUG_POSITION,
    MUG_QUATERNION,
    STATE_DIM,
    count_column,
    mug_under_tap,
)
from daf.errors import run_script
from daf.training.buffer import row_states
from daf.training.checkpoint import load_checkpoint

PLACES = {"place(machine_platform)": "coffee", "place(bean_tap)": "bean",
          "place(tea_tap)": "tea"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("--from", dest="first", type=int, default=0,
                    help="count only the run's episodes numbered from this on")
    ap.add_argument("--before", type=int, default=None,
                    help="count only the run's episodes numbered below this")
    args = ap.parse_args()
    ckpt = load_checkpoint(args.checkpoint)
    b = ckpt.buffer
    states = row_states(b, STATE_DIM)
    if states is None:
        raise SystemExit(f"{args.checkpoint} is not a Kitchen run on the features (obs='state') "
                         "nor one that records the state (model.decoder_target='state')")
    names = list(ckpt.library.names)
    episode, skills, feasible = b["episode"], b["skills"], b["feasible"] > 0.5
    # rows with a next row of the same episode, in the asked range of episodes
    has_next = np.zeros(len(episode), dtype=bool)
    has_next[:-1] = episode[1:] == episode[:-1]
    keep = has_next & (episode >= args.first)
    if args.before is not None:
        keep &= episode < args.before
    after = np.roll(states, -1, axis=0)  # the next row's state (valid where has_next)
    mug_beans, hopper = count_column("mug", "bean"), count_column("coffee_machine", "bean")
    episodes = np.unique(episode[keep])
    print(f"{args.checkpoint}: {len(episodes)} episodes"
          + (f" numbered {args.first}..{args.before - 1}" if args.before is not None else ""))

    rows = keep & (skills == names.index("pour(coffee_machine)")) & (
        states[:, mug_beans] >= MIN_BEANS)
    landed = rows & feasible & (after[:, hopper] >= MIN_BEANS)
    print(f"  pour(coffee_machine) with >= {MIN_BEANS} beans in the mug: {rows.sum()} tried, "
          f"{(rows & feasible).sum()} feasible, {landed.sum()} left >= {MIN_BEANS} in the hopper "
          f"(in {len(np.unique(episode[landed]))} episodes)")
    for name, kind in PLACES.items():
        rows = keep & (skills == names.index(name))
        if kind == "coffee":
            rows &= states[:, hopper] >= MIN_BEANS
        done = rows & feasible
        window = np.array([done[i] and mug_under_tap(after[i, MUG_POSITION],
                                                     after[i, MUG_QUATERNION], kind)
                           for i in range(len(done))])
        mug_kind = count_column("mug", kind)
        filled = done & (after[:, mug_kind] > states[:, mug_kind])
        cond = f" with >= {MIN_BEANS} beans in the hopper" if kind == "coffee" else ""
        print(f"  {name}{cond}: {rows.sum()} tried, {done.sum()} feasible, "
              f"{window.sum()} left the mug in the tap's window "
              f"({window.sum() / max(done.sum(), 1):.2f} of the feasible), "
              f"{filled.sum()} filled it with {kind} (in {len(np.unique(episode[filled]))} "
              "episodes)")


if __name__ == "__main__":
    run_script(main)
