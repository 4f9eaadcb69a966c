"""DAF's plan-completion calibration measured on enough plans to compare models.

``daf plot`` draws the calibration of one snapshot from 5 episodes per task (about 50
plans), which keeps the figure under a minute but leaves its ECE at the mercy of chance.
This runs the same measurement (:func:`daf.experiments.calibration.collect_pairs`: every
decision of the greedy planner, its predicted completion probability against whether the
plan completes open loop) with more episodes on each given snapshot, and reports per
snapshot and pooled the ECE with a 95% bootstrap interval. Writes ``<out>/<run>.json``
(the pairs included) and ``<out>/<run>.png`` per snapshot and ``<out>/summary.json``.

    python scripts/calibration_seeds.py runs/tool-use/daf-seed{0,1,2}/checkpoints/model_001000.pt \\
        --episodes 20 --out results/tool-use/calibration_seeds
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from daf.errors import run_script
from daf.experiments.calibration import (
    CalibrationConfig,
    bootstrap_ece,
    collect_pairs,
    draw_reliability,
    reliability,
)


def run_name(path: Path) -> str:
    """``runs/tool-use/daf-seed0/checkpoints/model_001000.pt`` -> ``daf-seed0_001000``."""
    return f"{path.parent.parent.name}_{path.stem.removeprefix('model_')}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("snapshots", type=Path, nargs="+")
    ap.add_argument("--episodes", type=int, default=20, help="greedy episodes per task")
    ap.add_argument("--out", type=Path, default=Path("results/tool-use/calibration_seeds"))
    args = ap.parse_args()
    torch.set_num_threads(1)
    cfg = CalibrationConfig(episodes=args.episodes)
    args.out.mkdir(parents=True, exist_ok=True)
    summary: dict[str, object] = {"episodes_per_task": args.episodes, "seed": cfg.seed,
                                  "bins": cfg.bins, "runs": {}}
    pooled_p, pooled_o = [], []
    for path in args.snapshots:
        preds, outs = collect_pairs(path, cfg)
        rel = reliability(preds, outs, cfg.bins)
        lo, hi = bootstrap_ece(preds, outs, cfg.bins)
        name = run_name(path)
        draw_reliability(rel, f"{name}: ECE {rel.ece:.3f} [{lo:.2f}, {hi:.2f}] "
                              f"({len(preds)} plans)", args.out / f"{name}.png")
        record = {"snapshot": str(path), "plans": len(preds), "ece_95": [lo, hi],
                  "mean_prediction": float(preds.mean()), "completion_rate": float(outs.mean()),
                  **rel.to_dict(), "pairs": {"prediction": preds.tolist(),
                                             "outcome": outs.tolist()}}
        (args.out / f"{name}.json").write_text(json.dumps(record) + "\n")
        summary["runs"][name] = {k: record[k] for k in  # type: ignore[index]
                                 ("plans", "ece", "ece_95", "mean_prediction", "completion_rate")}
        print(f"{name}: {len(preds)} plans, ECE {rel.ece:.3f} [{lo:.3f}, {hi:.3f}], "
              f"mean prediction {preds.mean():.2f}, completion rate {outs.mean():.2f}",
              flush=True)
        pooled_p.append(preds)
        pooled_o.append(outs)
    p, o = np.concatenate(pooled_p), np.concatenate(pooled_o)
    rel = reliability(p, o, cfg.bins)
    lo, hi = bootstrap_ece(p, o, cfg.bins)
    summary["pooled"] = {"plans": len(p), "ece": rel.ece, "ece_95": [lo, hi]}
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"pooled: {len(p)} plans, ECE {rel.ece:.3f} [{lo:.3f}, {hi:.3f}]")


if __name__ == "__main__":
    run_script(main)
