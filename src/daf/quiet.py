"""Importing pybullet without its build banner on the user's terminal.

pybullet prints ``pybullet build time: ...`` from C when it is first imported;
:func:`import_pybullet_quietly` imports it with file descriptors 1 and 2 pointed at the null
device and C's buffers flushed there, so the banner never reaches a terminal or a ``--json``
reader.
"""

from __future__ import annotations

import ctypes
import os
import sys


def import_pybullet_quietly() -> None:
    """Import pybullet once, its banner discarded (a no-op once it is imported)."""
    if "pybullet" in sys.modules:
        return
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = {fd: os.dup(fd) for fd in (1, 2)}
    except (OSError, ValueError):  # no usable descriptors: import as is
        import pybullet  # noqa: F401
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in saved:
            os.dup2(null, fd)
        import pybullet  # noqa: F401

        ctypes.CDLL(None).fflush(None)  # the banner leaves C's buffers while they point nowhere
    finally:
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
        os.close(null)
