"""Figures drawn from committed files: logs, and data derived from snapshots.

``learning_curves``: success rate against collected episodes, one panel per task, mean and
standard deviation over seeds per method, like the paper's Fig. 3, with the scripted
agents' measured success (``results/agents/<agent>_<task>.json``: the plan-skeleton baseline
and the oracle) as labelled horizontal reference lines. The plan-score heatmaps and the
calibration diagram are redrawn from what re-running model snapshots once cached beside
their PNGs (``plan_scores.npz``, ``calibration.json``, :mod:`daf.experiments.derived`);
no snapshot is kept in ``results/``: recomputing those caches reads the snapshots of run
folders named explicitly (:func:`recompute_from_runs`). ``run_curves``: one run folder's
training and evaluation success.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from daf.errors import DafError
from daf.experiments.derived import save_figure

REFERENCE_AGENTS = {
    "oracle": ("oracle (scripted, privileged state)", "--", "0.25"),
    "plan-skeleton": ("plan skeleton (true skills, random params)", ":", "0.45"),
}
"""Reference agent -> (legend label, line style, colour)."""

_SETTINGS = ("tool-use", "stack", "kitchen-pixels")
PAPER_LABELS = {"daf": "DAF", "daf-no-rnn": "DAF (no RNN)", "gc-planet": "GC-PlaNet",
                "daf-unsure": "DAF + unsure exploration",
                "daf-relative": "DAF + relative features",
                "daf-scripted": "DAF + scripted red starts (privileged)",
                "daf-ensemble": "DAF ensemble of 3",
                "daf-ensemble-narrow": "DAF ensemble of 3, 128 wide",
                "daf-narrow": "DAF, 128 wide",
                "daf-wide": "DAF, 384 wide",
                "daf-ema": "DAF, averaged weights",
                "daf-weight-decay": "DAF, weight decay 0.1",
                "daf-batch-256": "DAF, batch 256",
                "daf-batch-32": "DAF, batch 32",
                "daf-batch-16": "DAF, batch 16",
                "daf-epsilon-0.1": "DAF, explore epsilon 0.1",
                "daf-epsilon-0.4": "DAF, explore epsilon 0.4",
                "daf-probes-eval-3000": "DAF + affordance probes, 3000 plans at evaluation",
                "daf-goals": "DAF + goal labels of every step",
                "daf-params-goal": "DAF + goal labels + goal-weighted parameter proposal",
                "daf-lr-3e-4": "DAF, learning rate 3e-4",
                "daf-lr-3e-3": "DAF, learning rate 3e-3",
                "daf-dropout-0.1": "DAF, dropout 0.1",
                "daf-dropout-0.2": "DAF, dropout 0.2",
                "daf-archive": "DAF + archive starts",
                "daf-archive-relative": "DAF + archive starts + relative features",
                "daf-archive-obs-norm": "DAF + archive starts + standardised observations",
                "daf-archive-hopeless-explore": "DAF + archive starts + hopeless steps explored",
                "daf-archive-centred": "DAF + archive starts, centred placement",
                "daf-archive-ensemble": "DAF ensemble of 3 + archive starts",
                "daf-archive-progress": "DAF + archive starts weighted by progress",
                "daf-archive-params": "DAF + archive starts + learned parameter proposal",
                "daf-archive-ensemble-params":
                    "DAF ensemble of 3 + archive starts + learned parameter proposal",
                "daf-archive-params-goal":
                    "DAF + archive starts + parameter proposal weighted to goal-reaching steps",
                "daf-archive-goals": "DAF + archive starts + step goal labels",
                "scratch-archive": "DAF from scratch + archive starts",
                "scratch-archive-goals": "DAF from scratch + archive starts + step goal labels",
                "finetune-archive": "DAF fine-tuned from get-tea + archive starts",
                "finetune-archive-goals": "DAF fine-tuned + archive starts + step goal labels",
                "finetune-archive-goals-decoder":
                    "DAF fine-tuned + archive starts + step goal labels + obs. decoder",
                "finetune-archive-goals-decoder-unsure":
                    "DAF fine-tuned + archive starts + step goal labels + obs. decoder "
                    "+ unsure exploration",
                "finetune-archive-goals-decoder-fresh-pi":
                    "DAF fine-tuned + archive starts + step goal labels + obs. decoder, "
                    "fresh f_pi",
                "scratch-archive-goals-decoder":
                    "DAF from scratch + archive starts + step goal labels + obs. decoder",
                "get-tea-decoder": "DAF + obs. decoder on get-tea (the decoder runs' source)",
                "features-archive-goals": "on the features: DAF + archive + step goals",
                "features-archive-goals-task-pi":
                    "on the features: DAF + archive + step goals + f_pi(z, g)",
                "features-archive-goals-task-pi-unsure":
                    "on the features: ... + f_pi(z, g) + unsure expl.",
                "features-archive-goals-hopeless-explore":
                    "on the features: DAF + archive + step goals + hopeless steps explored",
                "features-archive-goals-decoder-hopeless-explore":
                    "on the features: ... + obs. decoder + hopeless steps explored",
                "daf-archive-goals-hopeless-explore":
                    "DAF + archive + step goals + hopeless steps explored",
                "daf-archive-goals-state-decoder-hopeless-explore":
                    "DAF + ... + state decoder (privileged) + hopeless steps explored",
                "features-archive-goals-decoder-hopeless-explore-afforded":
                    "on the features: ... + explorer's theta any afforded draw",
                "daf-archive-goals-state-decoder-hopeless-explore-afforded":
                    "DAF + ... + state decoder + explorer's theta any afforded draw",
                "daf-archive-goals-state-decoder-hopeless-explore-afforded-presence":
                    "DAF + ... + afforded draw + channel presence in f_enc",
                "daf-archive-goals-heavy-state-decoder-hopeless-explore-afforded":
                    "DAF + ... + afforded draw, state decoder weighed 0.5",
                "daf-archive-goals-state-decoder-hopeless-explore-afforded-distill":
                    "DAF + ... + afforded draw + f_enc distilled from the rollout",
                "daf-archive-goals-state-decoder-hopeless-explore-afforded-big-beads":
                    "DAF + ... + afforded draw, beads drawn 3x their size",
                "daf-archive-goals-state-decoder-hopeless-explore-afforded-big-beads-params":
                    "DAF + ... + beads drawn 3x their size + parameter proposal f_theta",
                "daf-archive-goals-state-decoder-hopeless-explore-afforded-big-beads-params-"
                "shift": "DAF + ... + parameter proposal f_theta + frames shifted 1 pixel",
                "daf-archive-goals-state-decoder-hopeless-explore-afforded-big-beads-shift":
                    "DAF + ... + beads drawn 3x their size + frames shifted 1 pixel",
                "plan-skeleton": "plan skeleton", "oracle": "oracle",
                "get-tea": "DAF on get-tea (the source)", "scratch": "DAF from scratch",
                "finetune": "DAF fine-tuned from get-tea",
                # the named configurations, as the experiments now name their methods
                **{f"{s}-paper": "DAF (the paper's)" for s in _SETTINGS},
                **{f"{s}-mlp": "DAF (no RNN)" for s in _SETTINGS[:2]},
                **{f"{s}-gcplanet": "GC-PlaNet" for s in _SETTINGS},
                **{s: "DAF recipe" for s in _SETTINGS},
                "kitchen-tea": "DAF recipe on get-tea (the source)",
                "kitchen-coffee-finetune": "DAF recipe fine-tuned from get-tea",
                "kitchen-coffee-scratch": "DAF recipe from scratch",
                "no-probes": "DAF recipe without affordance probes",
                "eval-n-1000": "DAF recipe, N = 1000 at evaluation",
                "no-archive": "DAF recipe without archive starts",
                "no-param-proposal": "DAF recipe without f_theta"}


def reference_success(agents: Path, task: str) -> dict[str, tuple[float, int]]:
    """{agent: (success rate, episodes)} of the scripted agents measured on ``task``
    (files ``<agent>_<task>.json``, or ``<domain>_<agent>_<task>.json``)."""
    out = {}
    for agent in REFERENCE_AGENTS:
        found = sorted(agents.glob(f"*{agent}_{task}.json"))
        if found:
            path = found[0]
            d = json.loads(path.read_text())
            rate = d.get("success_by_task", {}).get(task, d["success_rate"])
            out[agent] = (float(rate), int(d["episodes"]))
    return out


def learning_curves(
    folder: Path, out: Path | None = None, agents: Path | None = None,
    methods: Sequence[str] | None = None,
) -> Path:
    """Draw ``folder/summary.json`` as ``folder/learning_curves.png``, with the reference
    agents of ``agents`` (default ``folder/../agents``) as horizontal lines.

    ``methods`` draws only those of the summary's methods, in that order (for example the
    paper's Fig. 3 methods out of an experiment that also holds variants beyond it), by
    default to ``folder/learning_curves_<m1>+<m2>...png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = folder / "summary.json"
    if not path.is_file():
        raise DafError(f"no results at {path}; run `daf experiment {folder.name}` first")
    summary = json.loads(path.read_text())
    if methods:
        unknown = [m for m in methods if m not in summary]
        if unknown:
            raise DafError(f"method {unknown[0]!r} has no results in {path}; allowed: "
                           f"{', '.join(summary)}")
        summary = {m: summary[m] for m in dict.fromkeys(methods)}
        out = out or folder / f"learning_curves_{'+'.join(summary)}.png"
    agents_dir = agents if agents is not None else folder.parent / "agents"
    tasks = sorted({t for m in summary.values() for t in m})
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.4 * len(tasks), 4.4), squeeze=False)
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
            plural = "s" if seeds != 1 else ""
            label = f"{PAPER_LABELS.get(method, method)} ({seeds} seed{plural})"
            (line,) = ax.plot(n, mean, label=label)
            ax.fill_between(n, lo, hi, color=line.get_color(), alpha=0.2)
        for agent, (rate, episodes) in reference_success(agents_dir, task).items():
            label, style, colour = REFERENCE_AGENTS[agent]
            ax.axhline(rate, ls=style, color=colour, lw=1.2,
                       label=f"{label}: {rate:.2f} ({episodes} ep.)")
        ax.set_title(f"{folder.name}: {task}")
        ax.set_xlabel("collected episodes")
        ax.set_ylabel("success rate")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    fig.tight_layout()  # before the legends below the axes, which would squash them
    for ax in axes[0]:
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), frameon=False)
    out = out or folder / "learning_curves.png"
    save_figure(fig, out, dpi=120)
    plt.close(fig)
    return out


def plot_experiment(folder: Path, agents: Path | None = None, runs: Sequence[Path] = ()
                    ) -> list[Path]:
    """Every figure of an experiment from its committed files, reading no model snapshot:
    the learning curves (from ``logs/`` and ``summary.json``, with the reference agents),
    and where their caches are present the plan-score heatmaps (``plan_scores.png`` from
    ``plan_scores.npz``) and DAF's calibration (``calibration.png`` from
    ``calibration.json``).

    ``runs`` (run folders, or folders holding them) recomputes those caches first from the
    runs' snapshots (:func:`recompute_from_runs`)."""
    from daf.experiments.calibration import redraw_calibration
    from daf.experiments.heatmaps import redraw_heatmaps
    from daf.experiments.sweeps import write_summary

    if not (folder / "logs").is_dir():
        raise DafError(f"no logs at {folder / 'logs'}; run `daf experiment {folder.name}` first")
    snaps = run_snapshots(folder, runs) if runs else {}  # a mistake in runs: nothing drawn
    write_summary(folder)
    out = [learning_curves(folder, agents=agents)]
    if snaps:
        return out + recompute_from_runs(folder, snaps)
    if (folder / "plan_scores.npz").is_file():
        out += [redraw_heatmaps(folder / "plan_scores.npz", folder / "plan_scores.png"),
                folder / "plan_scores.npz"]
    if (folder / "calibration.json").is_file():
        redraw_calibration(folder / "calibration.json", folder / "calibration.png")
        out += [folder / "calibration.png", folder / "calibration.json"]
    return out


HEATMAP_METHODS = {"daf": "DAF", "tool-use-paper": "DAF", "stack-paper": "DAF",
                   "gc-planet": "GC-PlaNet", "tool-use-gcplanet": "GC-PlaNet",
                   "stack-gcplanet": "GC-PlaNet"}
"""The experiment methods whose seed-0 snapshots the heatmaps (and, DAF, calibration) use,
with their panel labels: the paper's DAF and GC-PlaNet (Fig. 4), under the earlier method
names and the named configurations'."""


def find_runs(paths: Sequence[Path]) -> dict[str, Path]:
    """{method: run folder} of the DAF and GC-PlaNet runs among ``paths``: each a run folder
    (``<method>-seed<k>/checkpoints/``) or a folder holding run folders, of which the
    ``<method>-seed0`` ones count (the sweeps' layout, ``runs/<experiment>/``)."""
    allowed = ("allowed: run folders daf-seed<k> or gc-planet-seed<k> (or tool-use-paper, "
               "stack-paper, tool-use-gcplanet, stack-gcplanet) holding checkpoints/model_*.pt, "
               "or a folder holding them (runs/<experiment>)")
    found: dict[str, Path] = {}
    for path in paths:
        if not path.is_dir():
            raise DafError(f"--runs {path}: no such folder; {allowed}")
        explicit = (path / "checkpoints").is_dir()
        candidates = [path] if explicit else sorted(
            c for c in path.iterdir() if (c / "checkpoints").is_dir() and c.name.endswith("-seed0"))
        for run in candidates:
            method = run.name.rsplit("-seed", 1)[0] if "-seed" in run.name else ""
            if method not in HEATMAP_METHODS:
                if explicit:
                    raise DafError(f"--runs {run}: not a DAF or GC-PlaNet run; {allowed}")
                continue
            same = [m for m in found if HEATMAP_METHODS[m] == HEATMAP_METHODS[method]]
            if same and found[same[0]] != run:
                raise DafError(f"--runs names two {HEATMAP_METHODS[method]} runs, "
                               f"{found[same[0]]} and {run}; name one")
            found[method] = run
    if not found:
        raise DafError(f"--runs {' '.join(map(str, paths))}: no DAF or GC-PlaNet run; {allowed}")
    return found


def run_snapshots(folder: Path, runs: Sequence[Path]) -> dict[str, list[Path]]:
    """{method label: snapshot files} of the DAF and GC-PlaNet runs in ``runs``
    (:func:`find_runs`): each run's ``checkpoints/model_*.pt`` nearest the episodes of the
    panels already cached in ``folder/plan_scores.npz`` (the experiment's
    ``snapshot_episodes`` where none are), as the sweeps chose them."""
    from daf.experiments.heatmaps import UNREADABLE, read_panels
    from daf.experiments.sweeps import EXPERIMENTS, Experiment, nearest_snapshots

    found = find_runs(runs)
    cached: dict[str, list[int]] = {}
    if (folder / "plan_scores.npz").is_file():
        try:
            for panel in read_panels(folder / "plan_scores.npz")[2]:
                cached.setdefault(panel.label, []).append(panel.episodes)
        except UNREADABLE:
            cached = {}
    exp = EXPERIMENTS.get(folder.name)
    default = exp.snapshot_episodes if exp else Experiment("", {}).snapshot_episodes
    snaps: dict[str, list[Path]] = {}
    for method, run in found.items():
        label = HEATMAP_METHODS[method]
        chosen = list(nearest_snapshots(run, cached.get(label) or default).values())
        if not chosen:
            raise DafError(f"--runs {run}: no checkpoints/model_*.pt in it")
        snaps[label] = chosen
    return snaps


def recompute_from_runs(folder: Path, snaps: dict[str, list[Path]]) -> list[Path]:
    """Re-run the snapshots ``snaps`` (:func:`run_snapshots`) for the plan-score heatmaps
    and, on DAF's last snapshot, the calibration diagram, rewriting their caches and PNGs in
    ``folder``. Tool-Use runs only."""
    from daf.envs.tool_use import ToolUseEnv
    from daf.experiments.calibration import calibration_figure
    from daf.experiments.heatmaps import HeatmapConfig, plan_score_heatmaps
    from daf.training.checkpoint import load_policy

    env_cfg = load_policy(next(iter(snaps.values()))[0]).config.env
    if env_cfg.domain != "tool-use":
        # The heatmaps grid grasp(tool) over the hook, and calibration replays episodes.
        raise DafError(f"the plan-score heatmaps and calibration are drawn for Tool-Use runs "
                       f"only; these are {env_cfg.domain} runs")
    tasks = tuple(ToolUseEnv.task_mixtures.get(env_cfg.task, (env_cfg.task,)))
    cache = folder / "plan_scores.npz"
    out = [plan_score_heatmaps(snaps, folder / "plan_scores.png", HeatmapConfig(tasks=tasks),
                               cache=cache, recompute=True), cache]
    if "DAF" in snaps:
        calibration_figure(snaps["DAF"][-1], folder / "calibration.png",
                           folder / "calibration.json", recompute=True)
        out += [folder / "calibration.png", folder / "calibration.json"]
    return out


def is_run_folder(folder: Path) -> bool:
    """Whether ``folder`` holds a run's scalar logs (``eval.csv`` or ``train.csv``)."""
    return (folder / "eval.csv").is_file() or (folder / "train.csv").is_file()


def read_train(path: Path) -> dict[str, list[tuple[int, float]]]:
    """``train.csv`` -> {task: [(episodes, training success), ...]} (the column
    ``train_success/<task>``; ``""`` for ``train_success``, every task together); empty
    and NaN cells (an iteration without an episode of the task) are left out."""
    import csv
    import math

    out: dict[str, list[tuple[int, float]]] = {}
    with path.open() as f:
        for row in csv.DictReader(f):
            n = int(float(row["episodes"]))
            for key, value in row.items():
                if key == "train_success" or key.startswith("train_success/"):
                    if value not in ("", None) and not math.isnan(float(value)):
                        out.setdefault(key.partition("/")[2], []).append((n, float(value)))
    return out


def moving_mean(points: Sequence[tuple[int, float]], window: int) -> list[float]:
    """At each point, the mean of the values within the last ``window`` episodes (the
    point's included)."""
    return [sum(v for m, v in points if n - window < m <= n)
            / sum(1 for m, _ in points if n - window < m <= n) for n, _ in points]


def run_curves(run: Path, out: Path | None = None, window: int = 100) -> Path:
    """Draw one run folder's learning curves, one panel per task: training success per
    logged iteration (``train.csv``, faint), its moving mean over ``window`` episodes, and
    the evaluation success (``eval.csv``), to ``out`` (default
    ``run/learning_curves.png``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from daf.experiments.sweeps import read_eval

    if not is_run_folder(run):
        raise DafError(f"{run} is not a run folder: no eval.csv or train.csv in it")
    if window < 1:
        raise DafError(f"--window must be at least 1 episode, not {window}")
    train = read_train(run / "train.csv") if (run / "train.csv").is_file() else {}
    evals = read_eval(run / "eval.csv") if (run / "eval.csv").is_file() else {}
    tasks = sorted((set(train) - {""}) | set(evals)) or [""]
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.4 * len(tasks), 4.0), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        which = task if task in train else ""
        pts = train.get(which, [])
        if pts:
            what = "training success" + ("" if which or task == "" else " (all tasks)")
            n = [p[0] for p in pts]
            ax.plot(n, [p[1] for p in pts], color="C0", alpha=0.25, lw=0.8,
                    label=f"{what}, per iteration")
            ax.plot(n, moving_mean(pts, window), color="C0",
                    label=f"{what}, mean over {window} episodes")
        if evals.get(task):
            ax.plot(*zip(*evals[task], strict=True), "o-", color="C3", ms=3,
                    label="evaluation success")
        ax.set_title(f"{run.name}: {task or 'all tasks'}")
        ax.set_xlabel("collected episodes")
        ax.set_ylabel("success rate")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    out = out or run / "learning_curves.png"
    save_figure(fig, out, dpi=120)
    plt.close(fig)
    return out
