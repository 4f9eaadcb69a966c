"""The base of every error daf raises for a user's mistake (bad input, bad config).

The ``daf`` command prints such errors as one line, without a traceback; so does every
script of ``benchmarks/``, through :func:`run_script`.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path


class DafError(ValueError):
    """A user-facing error with a one-line message naming what is wrong and what is allowed."""


def is_user_error(exc: BaseException) -> bool:
    """Errors daf defines for bad input: DafError, or any ValueError subclass of daf's own."""
    cls = type(exc)
    return isinstance(exc, DafError) or (
        isinstance(exc, ValueError) and cls.__module__.startswith("daf.")
    )


def run_reporting(prog: str, fn: Callable[[], object]) -> int:
    """Call ``fn`` and give the exit status: 0 when it returns (or its own status, if it
    returns an int), 2 after printing a user error as the one line ``<prog>: error: <message>``,
    130 after ``<prog>: interrupted``. Anything else is a bug and propagates as usual. The
    one place both the ``daf`` command and the scripts turn errors into lines."""
    try:
        status = fn()
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if not is_user_error(exc):
            raise
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    return status if isinstance(status, int) else 0


def run_script(main: Callable[[], object]) -> None:
    """Run a script's ``main`` under :func:`run_reporting`, named after the script file,
    and exit with its status."""
    sys.exit(run_reporting(Path(sys.argv[0]).name, main))
