"""Training-episode success of one task per block of episodes, read from runs' train.csv.

The held-out evaluations count 20 episodes per task; the collected episodes (planner plus
exploration) are many more, so their success rate moves less from one block to the next.
Prints, per run folder, the mean of the logged ``train_success/<task>`` over the
iterations whose episode count falls in each block of ``--block`` episodes.

    python scripts/train_success_blocks.py --task get-coffee \
        runs/kitchen-pixels-high/daf-archive-goals-state-decoder-hopeless-explore-seed0
"""

from __future__ import annotations

import argparse
from pathlib import Path

from daf.errors import run_script
from daf.training.logger import read_csv


def blocks(rows: list[dict[str, str]], column: str, block: int) -> dict[int, float]:
    """Mean of ``column`` per block of episodes, keyed by the block's last episode."""
    sums: dict[int, list[float]] = {}
    for row in rows:
        value = row.get(column, "")
        if value == "":
            continue
        end = -(-int(row["episodes"]) // block) * block
        sums.setdefault(end, []).append(float(value))
    return {end: sum(v) / len(v) for end, v in sorted(sums.items())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path, nargs="+", help="run folders (each with train.csv)")
    ap.add_argument("--task", default="get-coffee")
    ap.add_argument("--block", type=int, default=100)
    args = ap.parse_args()
    if args.block <= 0:
        raise SystemExit(f"--block must be positive, got {args.block}")
    column = f"train_success/{args.task}"
    for run in args.runs:
        path = run / "train.csv"
        if not path.is_file():
            raise SystemExit(f"{run} is not a run folder: no train.csv")
        rows = read_csv(path)
        if rows and column not in rows[0]:
            tasks = [c.split("/", 1)[1] for c in rows[0] if c.startswith("train_success/")]
            raise SystemExit(f"{path} logs no {column}; tasks logged: {', '.join(tasks)}")
        means = blocks(rows, column, args.block)
        print(f"{run}: {args.task} training success per {args.block} episodes")
        print("  " + "  ".join(f"{end}: {m:.2f}" for end, m in means.items()))


if __name__ == "__main__":
    run_script(main)
