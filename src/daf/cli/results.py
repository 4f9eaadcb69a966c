"""``daf test-eval`` (an experiment's numbers of record) and ``daf table`` (README rows)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import tyro

from daf.cli.common import check_threads
from daf.errors import DafError


@dataclass(frozen=True)
class EvalTestSplit:
    """Evaluate each run's final model of an experiment on the test seeds, then write the
    experiment's test_summary.json.

    Each run's checkpoints/latest.pt is played on the first ``--episodes`` test seeds per
    task into results/<name>/test/<config>-seed<k>.json (``daf eval --split test --out``);
    results/<name>/test_summary.json is then written from those files alone. A run whose
    file exists is not evaluated again: the test seeds are played once per final model.
    Without run folders (a shipped model evaluated with ``daf eval --split test --out``)
    only the summary is written."""

    name: tyro.conf.Positional[str]
    """Experiment name (its runs are <runs>/<name>/<config>-seed<k>/)."""
    episodes: int = 100
    """Test episodes per task and run."""
    runs: Path = Path("runs")
    """Where the run folders are (``daf experiment --runs``)."""
    results: Path = Path("results")
    """Where the test results and the summary go."""
    threads: int = 1
    """torch threads for the planner (see ``daf eval --threads``)."""


def run_test_eval(cmd: EvalTestSplit) -> int:
    from daf.cli.train import Eval, run_eval
    from daf.experiments.testset import TEST_DIR, write_test_summary
    from daf.training.checkpoint import CHECKPOINT_DIR, LATEST

    check_threads(cmd.threads)
    folder = cmd.results / cmd.name
    run_root = cmd.runs / cmd.name
    runs = sorted(p for p in run_root.glob("*-seed*") if (p / CHECKPOINT_DIR / LATEST).is_file())
    if not runs and not (folder / TEST_DIR).is_dir():
        raise DafError(f"no runs with checkpoints in {run_root} and no test results in "
                       f"{folder / TEST_DIR}")
    if not runs:
        print(f"no runs with checkpoints in {run_root}: the summary is of the files in "
              f"{folder / TEST_DIR}")
    for run in runs:
        out = folder / TEST_DIR / f"{run.name}.json"
        if out.is_file():
            print(f"{out}: kept (the test seeds are played once per final model)")
            continue
        run_eval(Eval(checkpoint=run / CHECKPOINT_DIR / LATEST, episodes=cmd.episodes,
                      split="test", out=out, threads=cmd.threads))
        print(f"{out}: written")
    print(f"summary: {write_test_summary(folder)}")
    return 0


@dataclass(frozen=True)
class Table:
    """Print the README's results-table rows (Markdown) from test_summary.json files.

    One row per experiment and task: the paper's number where known, then per configuration
    the test success, mean ± std over seeds [95% interval] (seeds × test episodes, training
    episodes), marked where fewer than 3 seeds; the last column names the summary file."""

    experiments: tyro.conf.Positional[tuple[str, ...]] = ()
    """Experiments whose results/<name>/test_summary.json to read (default: every one)."""
    results: Path = Path("results")
    """Where the experiments' folders are."""
    out: Path | None = None
    """Also write the rows to this file."""


def run_table(cmd: Table) -> int:
    from daf.experiments.testset import SUMMARY_FILE, results_table

    if cmd.experiments:
        paths = [cmd.results / name / SUMMARY_FILE for name in cmd.experiments]
    else:
        paths = sorted(cmd.results.glob(f"*/{SUMMARY_FILE}"))
        if not paths:
            raise DafError(f"no {SUMMARY_FILE} under {cmd.results}; write them with "
                           "`daf test-eval NAME`")
    table = results_table(paths)
    print(table, end="")
    if cmd.out is not None:
        from daf.experiments.derived import atomic_write

        atomic_write(cmd.out, table)
    return 0
