"""Figures drawn from committed files: logs, and data derived from snapshots.

``learning_curves``: success rate against collected episodes, one panel per task, mean and
standard deviation over seeds per method, like the paper's Fig. 3, with the scripted
agents' measured success (``results/agents/<agent>_<task>.json``: the plan-skeleton baseline
and the oracle) as labelled horizontal reference lines. The plan-score heatmaps and the
calibration diagram re-run snapshots once and then redraw from what they cached beside
their PNGs (:mod:`daf.experiments.derived`).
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


def plot_experiment(folder: Path, agents: Path | None = None, recompute: bool = False
                    ) -> list[Path]:
    """Every figure of an experiment from its committed files: the learning curves (from
    ``logs/`` and ``summary.json``, with the reference agents), and, where
    ``snapshots/<method>/`` holds model snapshots of a Tool-Use run, the plan-score heatmaps
    (``plan_scores.png``, DAF and GC-PlaNet side by side) and DAF's calibration at its last
    snapshot (``calibration.png``, ``calibration.json``). Those two are drawn from the data
    cached in ``plan_scores.npz`` and ``calibration.json`` while it matches the snapshot files
    and settings; ``recompute`` re-runs the snapshots regardless."""
    from daf.experiments.calibration import calibration_figure
    from daf.experiments.heatmaps import HeatmapConfig, plan_score_heatmaps, snapshot_files
    from daf.experiments.sweeps import write_summary
    from daf.training.checkpoint import load_policy

    if not (folder / "logs").is_dir():
        raise DafError(f"no logs at {folder / 'logs'}; run `daf experiment {folder.name}` first")
    write_summary(folder)
    out = [learning_curves(folder, agents=agents)]
    snaps = {PAPER_LABELS.get(m, m): snapshot_files(folder / "snapshots" / m)
             for m in ("daf", "gc-planet")}
    snaps = {k: v for k, v in snaps.items() if v}
    if not snaps:
        return out
    env_cfg = load_policy(next(iter(snaps.values()))[0]).config.env
    if env_cfg.domain != "tool-use":
        # The heatmaps grid grasp(tool) over the hook, and calibration replays episodes
        # (minutes for Kitchen); both are drawn for Tool-Use experiments only.
        return out
    from daf.envs.tool_use import ToolUseEnv

    tasks = tuple(ToolUseEnv.task_mixtures.get(env_cfg.task, (env_cfg.task,)))
    out.append(plan_score_heatmaps(snaps, folder / "plan_scores.png",
                                   HeatmapConfig(tasks=tasks), cache=folder / "plan_scores.npz",
                                   recompute=recompute))
    out.append(folder / "plan_scores.npz")
    if "DAF" in snaps:
        calibration_figure(snaps["DAF"][-1], folder / "calibration.png",
                           folder / "calibration.json", recompute=recompute)
        out += [folder / "calibration.png", folder / "calibration.json"]
    return out
