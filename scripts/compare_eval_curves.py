"""Paired learning curves: the same seeds' runs of two experiments, evaluation by evaluation.

Where two experiments differ only in how they evaluate (``tool-use-probes`` and
``tool-use-eval-3000``: the same training, N = 1000 or 3000 plans at evaluation), the i-th
run of ``--base`` and the i-th of ``--other`` are the same model evaluated on the same
held-out episodes at every evaluation, so their difference is paired. This draws both mean
curves per task (± the std over runs) and counts, over the (run, evaluation) pairs both have,
how many rose, stayed and fell. Writes ``<out>.png`` and ``<out>.json``.

    python scripts/compare_eval_curves.py \\
        --base results/tool-use-probes/logs/daf-seed{0,1,2} \\
        --other results/tool-use-eval-3000/logs/daf-probes-eval-3000-seed{0,1,2} \\
        --labels "N = 1000" "N = 3000" --from-episodes 300 \\
        --out results/tool-use-eval-3000/paired_n
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any

from daf.errors import run_script
from daf.experiments.derived import save_figure
from daf.experiments.sweeps import read_eval

Curves = dict[str, dict[int, float]]
"""task -> episodes -> success of one run."""


def read_run(folder: Path) -> Curves:
    """The evaluations of one run folder (its ``eval.csv``)."""
    path = folder / "eval.csv"
    if not path.is_file():
        raise SystemExit(f"error: no eval.csv in {folder} (give run log folders)")
    return {task: dict(points) for task, points in read_eval(path).items()}


def compare(base: list[Curves], other: list[Curves], from_episodes: int = 0) -> dict[str, Any]:
    """Per task: the mean and std over runs at every evaluation both sides have for every
    run (episodes >= ``from_episodes``), and the paired counts of the differences."""
    if len(base) != len(other) or not base:
        raise ValueError(f"base and other need the same number of runs (at least one), got "
                         f"{len(base)} and {len(other)}")
    out: dict[str, Any] = {}
    for task in sorted(set.intersection(*(set(c) for c in base + other))):
        points = sorted(e for e in set.intersection(*(set(c[task]) for c in base + other))
                        if e >= from_episodes)
        rose = same = fell = 0
        rows = []
        for e in points:
            b = [c[task][e] for c in base]
            o = [c[task][e] for c in other]
            for x, y in zip(b, o, strict=True):
                if abs(y - x) < 1e-9:
                    same += 1
                elif y > x:
                    rose += 1
                else:
                    fell += 1
            rows.append({"episodes": e, "base": statistics.fmean(b), "other": statistics.fmean(o),
                         "base_std": statistics.pstdev(b), "other_std": statistics.pstdev(o)})
        out[task] = {"points": rows, "rose": rose, "same": same, "fell": fell,
                     "base_mean": statistics.fmean(r["base"] for r in rows) if rows else None,
                     "other_mean": statistics.fmean(r["other"] for r in rows) if rows else None}
    return out


def draw(result: dict[str, Any], labels: tuple[str, str], title: str, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(result)
    fig, axes = plt.subplots(1, len(tasks), figsize=(5 * len(tasks), 3.8), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        rows = result[task]["points"]
        x = [r["episodes"] for r in rows]
        for side, label in zip(("base", "other"), labels, strict=True):
            m = [r[side] for r in rows]
            s = [r[f"{side}_std"] for r in rows]
            ax.plot(x, m, marker="o", label=label)
            ax.fill_between(x, [a - b for a, b in zip(m, s, strict=True)],
                            [a + b for a, b in zip(m, s, strict=True)], alpha=0.2)
        r = result[task]
        ax.set_title(f"{title}: {task} (rose {r['rose']}, same {r['same']}, fell {r['fell']})")
        ax.set_xlabel("collected episodes")
        ax.set_ylabel("success rate")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right")
    path = save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, nargs="+", required=True, help="run log folders")
    ap.add_argument("--other", type=Path, nargs="+", required=True,
                    help="the same runs' folders of the other experiment, in the same order")
    ap.add_argument("--labels", nargs=2, default=("base", "other"), metavar=("BASE", "OTHER"))
    ap.add_argument("--from-episodes", type=int, default=0,
                    help="leave out evaluations before this many episodes")
    ap.add_argument("--title", default="paired")
    ap.add_argument("--out", type=Path, required=True, help="writes OUT.png and OUT.json")
    args = ap.parse_args()
    if len(args.base) != len(args.other):
        sys.exit(f"error: --base has {len(args.base)} runs and --other {len(args.other)}; "
                 f"give the same runs in the same order")
    base = [read_run(f) for f in args.base]
    other = [read_run(f) for f in args.other]
    result = compare(base, other, args.from_episodes)
    labels = (args.labels[0], args.labels[1])
    args.out.parent.mkdir(parents=True, exist_ok=True)
    record = {"base": [str(f) for f in args.base], "other": [str(f) for f in args.other],
              "labels": list(labels), "from_episodes": args.from_episodes, "tasks": result}
    Path(f"{args.out}.json").write_text(json.dumps(record, indent=2) + "\n")
    print(draw(result, labels, args.title, Path(f"{args.out}.png")))
    for task, r in result.items():
        if not r["points"]:
            print(f"{task}: no evaluation that every run has")
            continue
        print(f"{task}: {labels[0]} {r['base_mean']:.3f} -> {labels[1]} {r['other_mean']:.3f} "
              f"over the evaluations; rose {r['rose']}, same {r['same']}, fell {r['fell']}")


if __name__ == "__main__":
    run_script(main)
