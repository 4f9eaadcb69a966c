"""The ``daf`` command: ``daf train``, ``daf eval``, ``daf demo``, ``daf check-env``, ...

Each subcommand is a frozen dataclass read by tyro; its field docstrings are its ``--help``.
This package is the one place that wires envs, agents, models and the training loop together.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any

import tyro

from daf.cli.check_env import CheckEnv, run_check_env
from daf.cli.experiment import Experiment, Plot, run_experiment_cmd, run_plot
from daf.cli.inspect import Inspect, run_inspect
from daf.cli.results import EvalTestSplit, Table, run_table, run_test_eval
from daf.cli.rollout import (
    DEMO_CHECKPOINT,
    Demo,
    RandomAgent,
    Rollout,
    make_agent,
    packaged_checkpoint,
    run_demo,
    run_rollout,
)
from daf.cli.train import Configs, Eval, Train, run_configs, run_eval, run_train
from daf.errors import DafError, run_reporting
from daf.runtime import tune_malloc_from_env

COMMANDS: dict[str, tuple[type, Callable[[Any], int]]] = {
    "demo": (Demo, run_demo),
    "rollout": (Rollout, run_rollout),
    "train": (Train, run_train),
    "configs": (Configs, run_configs),
    "eval": (Eval, run_eval),
    "experiment": (Experiment, run_experiment_cmd),
    "plot": (Plot, run_plot),
    "inspect": (Inspect, run_inspect),
    "test-eval": (EvalTestSplit, run_test_eval),
    "table": (Table, run_table),
    "check-env": (CheckEnv, run_check_env),
}


def _config_name(args: list[str]) -> tuple[str, list[str]]:
    """The configuration named on a ``daf train`` line (positional or ``--preset``), and the
    arguments with ``--preset X`` turned into the positional name."""
    rest: list[str] = []
    chosen: str | None = None
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--preset" and i + 1 < len(args):
            chosen, i = args[i + 1], i + 2
            continue
        if a.startswith("--preset="):
            chosen = a.split("=", 1)[1]
        else:
            rest.append(a)
        i += 1
    if chosen is not None:
        return chosen, [chosen, *rest]
    if rest and not rest[0].startswith("-"):
        return rest[0], rest
    return "tool-use", rest


def _parse(name: str, cls: type, args: list[str]) -> Any:
    if cls is not Train:
        return tyro.cli(cls, args=args, prog=f"daf {name}")
    from daf.configs import get_config

    chosen, args = _config_name(args)
    for _ in range(2):  # a name after other flags: parse again with its defaults
        cmd = tyro.cli(Train, args=args, prog=f"daf {name}",
                       default=Train(name=chosen, config=get_config(chosen)))
        if cmd.name == chosen:
            return cmd
        chosen = cmd.name
    raise DafError(f"could not settle the configuration name {chosen!r}")


def _usage() -> str:
    """``daf --help``: every subcommand with the first line of its docstring."""
    width = max(len(n) for n in COMMANDS)
    lines = ["usage: daf COMMAND [--help] ...", "", "commands:"]
    for n, (cls, _) in COMMANDS.items():
        paragraph = " ".join((cls.__doc__ or "").strip().split("\n\n")[0].split())
        first = paragraph.split(". ")[0].rstrip(".").replace("``", "")
        lines.append(f"  {n:<{width}}  {first}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``daf`` console command."""
    args = list(sys.argv[1:] if argv is None else argv)
    commands = COMMANDS
    if not args or args[0] not in commands:
        if args and not args[0].startswith("-"):
            print(f"daf: error: unknown command {args[0]!r}; allowed: {', '.join(commands)}",
                  file=sys.stderr)
            return 2
        helping = bool(args) and args[0] in ("-h", "--help")
        print(_usage(), file=sys.stdout if helping else sys.stderr)
        return 0 if helping else 2
    name = args[0]
    cls, run = commands[name]

    def command() -> int:
        tune_malloc_from_env()
        return run(_parse(name, cls, args[1:]))

    return run_reporting(f"daf {name}", command)



__all__ = [
    "COMMANDS", "DEMO_CHECKPOINT", "CheckEnv", "Configs", "Demo", "Eval", "EvalTestSplit",
    "Experiment", "Inspect", "Plot", "RandomAgent", "Rollout", "Table", "Train", "main",
    "make_agent", "packaged_checkpoint", "run_check_env", "run_configs", "run_demo",
    "run_eval", "run_experiment_cmd", "run_inspect", "run_plot", "run_rollout", "run_table",
    "run_test_eval", "run_train",
]
