"""``daf experiment`` (a sweep of the paper's figures) and ``daf plot``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tyro

from daf.errors import DafError


@dataclass(frozen=True)
class Experiment:
    """Run (or resume) a sweep of named configurations x seeds in worker processes. It
    writes results/<name>/summary.json and the runs' logs."""

    name: tyro.conf.Positional[str]
    """Experiment name (tool-use, stack, kitchen-pixels, kitchen-transfer, ...; an unknown
    name lists all)."""
    workers: int = 2
    """Runs trained at once (one process each)."""
    methods: tuple[str, ...] = ()
    """Subset of the experiment's methods (default: all)."""
    seeds: tuple[int, ...] = ()
    """Subset of seeds (default: the experiment's)."""
    episodes: int | None = None
    """Override the episode budget of every run (a resumed run stops there too, if it was
    started with a larger one)."""
    runs: Path = Path("runs")
    """Where run folders (checkpoints) go."""
    results: Path = Path("results")
    """Where summaries, logs and figures go."""
    threads: int | None = None
    """torch threads per worker, for started and resumed runs alike (default: each run's
    loop.torch_threads, 1). Keep workers x threads at most the cores."""


def run_experiment_cmd(cmd: Experiment) -> int:
    from daf.experiments.figures import plot_experiment
    from daf.experiments.sweeps import get_experiment, run_experiment

    exp = get_experiment(cmd.name)
    run_experiment(exp, cmd.runs, cmd.results, cmd.workers, cmd.methods or None,
                   cmd.seeds or None, cmd.episodes, cmd.threads)
    print(f"summary: {cmd.results / exp.name / 'summary.json'}")
    for path in plot_experiment(cmd.results / exp.name, runs=heatmap_runs(exp, cmd.runs)):
        print(f"figure: {path}")
    return 0


def heatmap_runs(exp: Any, runs: Path) -> list[Path]:
    """The seed-0 run folders of a Tool-Use experiment's paper DAF and GC-PlaNet methods
    that hold snapshots, whose plan scores and calibration the sweep then recomputes (none
    for other domains, which have no such figures)."""
    from daf.experiments.figures import HEATMAP_METHODS

    if any(exp.config(m).env.domain != "tool-use" for m in exp.methods):
        return []
    folders = [runs / exp.name / f"{m}-seed0" for m in exp.methods if m in HEATMAP_METHODS]
    return [f for f in folders if any((f / "checkpoints").glob("model_*.pt"))]


@dataclass(frozen=True)
class Plot:
    """Draw an experiment's figures from its committed logs and caches (results/<name>/),
    or one run folder's learning curves (``daf plot RUN_DIR``); no model snapshot is read
    unless --recompute --runs names run folders."""

    name: tyro.conf.Positional[str]
    """An experiment (results/<name>/ with logs/, or that folder itself), or a run folder
    (with eval.csv or train.csv, e.g. one written by ``daf train``)."""
    results: Path = Path("results")
    recompute: bool = False
    """Recompute the plan-score heatmaps and the calibration diagram (plan_scores.npz,
    calibration.json) from the snapshots of the runs named by --runs."""
    runs: tuple[Path, ...] = ()
    """With --recompute: the DAF and GC-PlaNet run folders (<method>-seed<k>/, their
    checkpoints/model_*.pt), or a folder holding them (runs/<experiment>/, whose -seed0 runs
    are used)."""
    methods: tuple[str, ...] = ()
    """Draw only the learning curves of these methods (for example ``daf daf-no-rnn
    gc-planet``, the paper's Fig. 3), to ``learning_curves_<methods>.png``; the other
    figures are left as they are."""
    out: Path | None = None
    """For a run folder: where to write its learning curves (default
    RUN_DIR/learning_curves.png)."""
    window: int = 100
    """For a run folder: episodes of the moving mean of the training success."""


def run_plot(cmd: Plot) -> int:
    from daf.experiments.figures import is_run_folder, learning_curves, plot_experiment, run_curves

    folder = cmd.results / cmd.name
    if not (folder / "logs").is_dir() and (Path(cmd.name) / "logs").is_dir():
        folder = Path(cmd.name)
    if not (folder / "logs").is_dir():
        if not is_run_folder(Path(cmd.name)):
            raise DafError(f"no logs at {folder / 'logs'}, and {cmd.name} is no run folder (no "
                           "eval.csv or train.csv); allowed: an experiment with results/<name>/"
                           "logs (`daf experiment NAME` writes it), or a run folder of `daf train`")
        if cmd.recompute or cmd.runs or cmd.methods:
            raise DafError("--recompute, --runs and --methods apply to an experiment, not to "
                           f"the run folder {cmd.name}")
        print(run_curves(Path(cmd.name), cmd.out, cmd.window))
        return 0
    if cmd.out is not None:
        raise DafError("--out applies to a run folder; an experiment's figures go to "
                       f"{folder}")
    if cmd.recompute != bool(cmd.runs):
        raise DafError("--recompute needs --runs DIR (the run folders whose checkpoints/"
                       "model_*.pt are re-run; results/ keeps no snapshots)" if cmd.recompute
                       else "--runs is read only with --recompute")
    if cmd.methods:
        from daf.experiments.sweeps import write_summary

        write_summary(folder)
        print(learning_curves(folder, methods=cmd.methods))
        return 0
    for path in plot_experiment(folder, runs=cmd.runs):
        print(path)
    return 0
