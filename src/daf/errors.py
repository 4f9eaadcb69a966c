"""The base of every error daf raises for a user's mistake (bad input, bad config).

The ``daf`` command prints such errors as one line, without a traceback; so does every
script of ``scripts/`` and ``benchmarks/``, through :func:`run_script`.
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


def run_script(main: Callable[[], object]) -> None:
    """Run a script's ``main``; a user error (a missing or model-only checkpoint, a bad
    config) ends it with one line ``<script>: error: <message>`` and status 2, not a
    traceback. Anything else is a bug and propagates as usual."""
    try:
        main()
    except KeyboardInterrupt:
        sys.exit(f"{Path(sys.argv[0]).name}: interrupted")
    except Exception as exc:
        if not is_user_error(exc):
            raise
        print(f"{Path(sys.argv[0]).name}: error: {exc}", file=sys.stderr)
        sys.exit(2)
