"""``daf inspect``: a run folder's numbers (validation and training success, replay buffer)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import tyro


@dataclass(frozen=True)
class Inspect:
    """Report what a run has learned and what its replay buffer holds; writes its figure."""

    run_dir: tyro.conf.Positional[Path]
    """A run folder written by daf train."""
    json: bool = False
    """Print the report as one JSON object instead of text."""
    out: Path | None = None
    """Where the figure and inspect.json go (default: the run folder)."""


def run_inspect(cmd: Inspect) -> int:
    from daf.experiments.inspect import format_report, inspect_run, write_figures

    report = inspect_run(cmd.run_dir)
    paths = write_figures(report, cmd.out or cmd.run_dir)
    if cmd.json:
        print(json.dumps(report.to_dict()))
    else:
        print(format_report(report))
        for path in paths:
            print(f"wrote {path}")
    return 0
