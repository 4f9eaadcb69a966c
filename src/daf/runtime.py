"""Process-wide settings that make CPU planning and training faster.

glibc's malloc hands freed memory back to the kernel as soon as more than a few MB lie free
at the top of the heap (its trim threshold follows the largest block freed so far), and
the next large allocation has to fault every page in again. One planning decision at
N = 1000 allocates and frees tens of MB of activations in blocks of 1-3 MB, and
``benchmarks/bench_planner.py --allocator default`` counts about 9000 page faults per
decision with the default settings against none after :func:`tune_malloc` (the
benchmark's JSON holds ``page_faults_per_decision`` and the latency of both). PyTorch's
CPU tuning guide makes the same point and suggests jemalloc or tcmalloc; this does it
without a preloaded library.

The ``daf`` command calls :func:`tune_malloc` before it runs anything; ``DAF_MALLOC=default``
in the environment leaves malloc alone. A Python program that plans with the library can
call it itself, once, at start-up.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

from daf.errors import DafError

MALLOC_MODES = ("tuned", "default")

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3

MMAP_THRESHOLD = 32 << 20
"""Blocks below 32 MiB (glibc's documented maximum on 64-bit) come from the heap, not from
a fresh mapping of their own."""
TRIM_THRESHOLD = 256 << 20
"""Up to 256 MiB of free heap stays mapped for the next allocation."""


def tune_malloc(mmap_threshold: int = MMAP_THRESHOLD, trim_threshold: int = TRIM_THRESHOLD) -> bool:
    """Keep freed blocks mapped for reuse (glibc ``mallopt``); False where not glibc Linux.

    Fixing either threshold also turns off glibc's own adjustment of both, so both are set.
    The cost is resident memory: up to ``trim_threshold`` bytes of freed heap are kept.
    """
    if not sys.platform.startswith("linux") or mmap_threshold < 0 or trim_threshold < 0:
        return False
    name = ctypes.util.find_library("c")
    if name is None:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # musl and others have no mallopt
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    ok_mmap = mallopt(_M_MMAP_THRESHOLD, min(mmap_threshold, 2**31 - 1)) == 1
    ok_trim = mallopt(_M_TRIM_THRESHOLD, min(trim_threshold, 2**31 - 1)) == 1
    return ok_mmap and ok_trim


def tune_malloc_from_env() -> bool:
    """:func:`tune_malloc` unless ``DAF_MALLOC`` is ``default`` (what the ``daf`` command does)."""
    mode = os.environ.get("DAF_MALLOC", "tuned").strip().lower() or "tuned"
    if mode not in MALLOC_MODES:
        raise DafError(f"DAF_MALLOC must be one of {', '.join(MALLOC_MODES)}, "
                       f"got {os.environ['DAF_MALLOC']!r}")
    return mode == "tuned" and tune_malloc()
