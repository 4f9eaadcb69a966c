"""Tabulate what ``scripts/ablate_num_samples.sh`` measured: success per model, task,
held-out seed set and N, then per group of models (the name before ``-seed``) and N the
mean over the models measured on every seed set, each model's own mean over the sets first.
Also writes those means as ``summary.json`` in the folder, in the experiments' format
(``{"<group>-n<N>": {task: [{"episodes": 1000, "success", "std", "seeds"}]}}``, std over
the models' means).

    python scripts/summarize_num_samples.py [results/tool-use/num_samples]
"""

from __future__ import annotations

import json
import re
import statistics
import sys
from collections import defaultdict
from pathlib import Path

from daf.errors import run_script

NAME = re.compile(r"(?P<model>.+-seed\d+)_(?P<task>[a-z-]+)_(?P<seed>\d+)_n(?P<n>\d+)\.json")

Cells = dict[tuple[str, str], dict[tuple[int, int], float]]
"""(model, task) -> (first held-out seed, N) -> success."""


def read_cells(folder: Path) -> Cells:
    """Every ``<model>_<task>_<seed>_n<N>.json`` (``daf eval --json`` output) in ``folder``."""
    cells: Cells = defaultdict(dict)
    for f in sorted(folder.glob("*.json")):
        m = NAME.fullmatch(f.name)
        if m is not None:
            success = json.loads(f.read_text())["success"][m["task"]]
            cells[(m["model"], m["task"])][(int(m["seed"]), int(m["n"]))] = success
    return dict(cells)


def group_means(cells: Cells) -> list[tuple[str, str, int, dict[str, float]]]:
    """(group, task, N, {model: mean over the seed sets}) for every group, task and N, with
    the group's models measured at N on every seed set any model of the task was measured
    on; the group's figure is the mean of those models' means."""
    out = []
    for task in sorted({t for _, t in cells}):
        sets = sorted({s for (_, t), row in cells.items() if t == task for s, _ in row})
        groups = sorted({mo.rsplit("-seed", 1)[0] for mo, t in cells if t == task})
        for group in groups:
            models = sorted(mo for mo, t in cells
                            if t == task and mo.rsplit("-seed", 1)[0] == group)
            for n in sorted({n for mo in models for _, n in cells[(mo, task)]}):
                per_model = {mo: statistics.mean(cells[(mo, task)][(s, n)] for s in sets)
                             for mo in models
                             if all((s, n) in cells[(mo, task)] for s in sets)}
                if per_model:
                    out.append((group, task, n, per_model))
    return out


def summary(cells: Cells, episodes: int = 1000) -> dict[str, dict[str, list[dict[str, float]]]]:
    """:func:`group_means` in the experiments' ``summary.json`` format (std over models)."""
    out: dict[str, dict[str, list[dict[str, float]]]] = {}
    for group, task, n, per_model in group_means(cells):
        values = list(per_model.values())
        out.setdefault(f"{group}-n{n}", {})[task] = [{
            "episodes": episodes, "success": statistics.mean(values),
            "std": statistics.pstdev(values), "seeds": len(values)}]
    return out


def main() -> None:
    folder = Path(sys.argv[1] if len(sys.argv) > 1 else "results/tool-use/num_samples")
    if not folder.is_dir():
        sys.exit(f"summarize_num_samples: no such folder: {folder}")
    cells = read_cells(folder)
    columns = sorted({key for row in cells.values() for key in row}, key=lambda k: (k[1], k[0]))
    print("model task | " + " | ".join(f"seeds {s}+ N={n}" for s, n in columns))
    for (model, task), row in sorted(cells.items()):
        print(f"{model} {task} | " + " | ".join(
            f"{row[c]:.3f}" if c in row else "-" for c in columns))
    print()
    for group, task, n, per_model in group_means(cells):
        models = list(per_model)
        print(f"{group} {task} N={n}: {statistics.mean(per_model.values()):.3f}, "
              f"mean of {len(models)} "
              f"model{'s' if len(models) > 1 else ''} ({', '.join(models)}) over every seed set")
    (folder / "summary.json").write_text(json.dumps(summary(cells), indent=1) + "\n")


if __name__ == "__main__":
    run_script(main)
