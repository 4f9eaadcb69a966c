"""How far exploration alone gets with and without archive starts (no learning).

Runs the loop's seed explorer (the feasible walk: random skills filtered by the env's
feasibility checker) for a number of training-style episodes, once from the env's start
states and once with archive starts (``daf.training.archive``), and prints, every
``--every`` episodes, how many exploration cells have been reached and in how many episodes
so far each task's goal was reached. The question it answers: does returning to rare cells
reach goals that a walk from the start state never reaches (Kitchen get-coffee, Tool-Use
stack)? Goal reached in training is what f_A needs before DAF can plan for a task at all.

    python scripts/probe_archive_exploration.py kitchen get-coffee --episodes 300
    python scripts/probe_archive_exploration.py tool-use stack --episodes 300 --prob 0.5
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import daf
from daf.errors import run_script
from daf.planning.explore import FeasibleWalk
from daf.training.archive import CellArchive
from daf.training.collector import SerialCollector


def explore(domain: str, task: str, episodes: int, prob: float, every: int,
            seed: int) -> list[dict[str, float]]:
    env = daf.make(domain, task=task, render_mode=None)
    archive = CellArchive(prob)  # at 0 it only watches: cells are counted, never returned to
    collector = SerialCollector(env, record_goal_step=False, archive=archive)
    rng = np.random.default_rng(seed)
    walk = FeasibleWalk(env.library, rng, env.is_feasible)
    goals = starts = cut = 0
    rows, t0 = [], time.perf_counter()
    seeds = [int(s) for s in rng.integers(1_000_000, size=episodes)]
    for i in range(0, episodes, every):
        batch = collector.collect(walk, seeds[i:i + every], task=task)
        goals += sum(e.success for e in batch)
        starts += archive.started  # counted per collect
        cut += archive.replays_cut
        rows.append({"episodes": i + len(batch), "goal_episodes": goals,
                     "cells": len(archive.cells), "archive_starts": starts,
                     "replays_cut": cut,
                     "seconds": round(time.perf_counter() - t0, 1)})
        print(json.dumps({"prob": prob, **rows[-1]}), flush=True)
    print("cells:", ", ".join(f"{k} ({c.visits}, {len(c.actions)} steps)"
                              for k, c in sorted(archive.cells.items())), flush=True)
    env.close()
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("domain")
    ap.add_argument("task")
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--prob", type=float, nargs="+", default=[0.0, 0.5])
    ap.add_argument("--every", type=int, default=25)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, help="write the rows of every probability as JSON")
    args = ap.parse_args()
    out = {str(p): explore(args.domain, args.task, args.episodes, p, args.every, args.seed)
           for p in args.prob}
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    run_script(main)
