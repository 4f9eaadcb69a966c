"""Whether two training runs are bit-identical: every logged value and every model snapshot.

    python benchmarks/compare_runs.py RUN_A RUN_B [--episodes 250] [--out FILE]

Compares the rows of ``seed.csv``, ``train.csv`` and ``eval.csv`` that both runs logged at
or below ``--episodes`` collected episodes (default: all the rows both have), value for
value as written, wall-clock columns aside; and the weights of every model snapshot
``checkpoints/model_<n>.pt`` both runs saved at n <= ``--episodes``, tensor for tensor.
Prints one JSON object with the counts and the first difference, and exits 1 when anything
differs (or nothing could be compared). Used to show that a named configuration trains
exactly as the preset it replaced (``docs/results.md``).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import Any

from daf.errors import DafError, run_script

LOGS = ("seed.csv", "train.csv", "eval.csv")
WALL_CLOCK = ("wall_s",)
"""Columns that hold times, not values of the run."""


def _rows(path: Path, limit: int | None) -> dict[int, dict[str, str]]:
    if not path.is_file():
        return {}
    with path.open() as f:
        rows = {int(float(r["episodes"])): r for r in csv.DictReader(f)}
    return {n: r for n, r in rows.items() if limit is None or n <= limit}


def compare_logs(a: Path, b: Path, limit: int | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name in LOGS:
        ra, rb = _rows(a / name, limit), _rows(b / name, limit)
        common = sorted(set(ra) & set(rb))
        values = equal = 0
        first = None
        for n in common:
            for key in sorted((set(ra[n]) | set(rb[n])) - set(WALL_CLOCK)):
                values += 1
                if ra[n].get(key) == rb[n].get(key):
                    equal += 1
                elif first is None:
                    first = {"episodes": n, "column": key, "a": ra[n].get(key),
                             "b": rb[n].get(key)}
        out[name] = {"rows": len(common), "values": values, "equal": equal,
                     "first_difference": first}
    return out


def compare_snapshots(a: Path, b: Path, limit: int | None) -> dict[str, Any]:
    import torch

    from daf.training.checkpoint import load_policy

    def snaps(run: Path) -> dict[int, Path]:
        found = {int(p.stem.split("_")[1]): p for p in (run / "checkpoints").glob("model_*.pt")
                 if p.stem.split("_")[1].isdigit()}
        return {n: p for n, p in found.items() if limit is None or n <= limit}

    sa, sb = snaps(a), snaps(b)
    compared, equal, first = [], 0, None
    for n in sorted(set(sa) & set(sb)):
        wa, wb = load_policy(sa[n]).model, load_policy(sb[n]).model
        same = wa.keys() == wb.keys() and all(torch.equal(wa[k], wb[k]) for k in wa)
        compared.append(n)
        equal += same
        if not same and first is None:
            first = n
    return {"episodes": compared, "equal": equal, "first_difference": first}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_a", type=Path)
    ap.add_argument("run_b", type=Path)
    ap.add_argument("--episodes", type=int, default=None)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    for run in (args.run_a, args.run_b):
        if not (run / "train.csv").is_file():
            raise DafError(f"{run} holds no train.csv; give two run folders written by daf train")
    logs = compare_logs(args.run_a, args.run_b, args.episodes)
    snapshots = compare_snapshots(args.run_a, args.run_b, args.episodes)
    identical = (all(v["values"] > 0 and v["equal"] == v["values"] for k, v in logs.items()
                     if k != "seed.csv" or v["rows"]) and snapshots["equal"] ==
                 len(snapshots["episodes"]) > 0)
    result = {"run_a": str(args.run_a), "run_b": str(args.run_b), "episodes": args.episodes,
              "logs": logs, "snapshots": snapshots, "identical": identical}
    text = json.dumps(result, indent=2)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
    print(text)
    sys.exit(0 if identical else 1)


if __name__ == "__main__":
    run_script(main)
