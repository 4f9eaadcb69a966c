"""Figures drawn from committed logs only (never from live models).

``learning_curves``: success rate against collected episodes, one panel per task, mean and
standard deviation over seeds per method, like the paper's Fig. 3.
"""

from __future__ import annotations

import json
from pathlib import Path

from daf.errors import DafError

PAPER_LABELS = {"daf": "DAF", "daf-no-rnn": "DAF (no RNN)", "gc-planet": "GC-PlaNet",
                "plan-skeleton": "plan skeleton", "oracle": "oracle"}


def learning_curves(folder: Path, out: Path | None = None) -> Path:
    """Draw ``folder/summary.json`` as ``folder/learning_curves.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = folder / "summary.json"
    if not path.is_file():
        raise DafError(f"no results at {path}; run `daf experiment {folder.name}` first")
    summary = json.loads(path.read_text())
    tasks = sorted({t for m in summary.values() for t in m})
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.2 * len(tasks), 3.4), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        for method, per_task in summary.items():
            pts = per_task.get(task)
            if not pts:
                continue
            n = [p["episodes"] for p in pts]
            mean = [p["success"] for p in pts]
            lo = [max(0.0, p["success"] - p["std"]) for p in pts]
            hi = [min(1.0, p["success"] + p["std"]) for p in pts]
            seeds = max(p["seeds"] for p in pts)
            (line,) = ax.plot(n, mean, label=f"{PAPER_LABELS.get(method, method)} ({seeds} seeds)")
            ax.fill_between(n, lo, hi, color=line.get_color(), alpha=0.2)
        ax.set_title(f"{folder.name}: {task}")
        ax.set_xlabel("collected episodes")
        ax.set_ylabel("success rate")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    out = out or folder / "learning_curves.png"
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
