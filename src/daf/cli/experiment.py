"""``daf experiment`` (a sweep of the paper's figures) and ``daf plot``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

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
    for path in plot_experiment(cmd.results / exp.name):
        print(f"figure: {path}")
    return 0


@dataclass(frozen=True)
class Plot:
    """Draw an experiment's figures from its committed logs (results/<name>/)."""

    name: tyro.conf.Positional[str]
    results: Path = Path("results")
    recompute: bool = False
    """Re-run the snapshots for the heatmaps and the calibration diagram even where the data
    cached beside them (plan_scores.npz, calibration.json) matches the snapshot files."""
    methods: tuple[str, ...] = ()
    """Draw only the learning curves of these methods (for example ``daf daf-no-rnn
    gc-planet``, the paper's Fig. 3), to ``learning_curves_<methods>.png``; the other
    figures are left as they are."""


def run_plot(cmd: Plot) -> int:
    from daf.experiments.figures import learning_curves, plot_experiment

    folder = cmd.results / cmd.name
    if not (folder / "logs").is_dir():
        raise DafError(f"no logs at {folder / 'logs'}; run `daf experiment {cmd.name}` first")
    if cmd.methods:
        from daf.experiments.sweeps import write_summary

        write_summary(folder)
        print(learning_curves(folder, methods=cmd.methods))
        return 0
    for path in plot_experiment(folder, recompute=cmd.recompute):
        print(path)
    return 0
