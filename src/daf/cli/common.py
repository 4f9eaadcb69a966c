"""What the ``daf`` subcommands share: checks of common flags and the progress bar."""

from __future__ import annotations

import sys
from typing import Any

from daf.errors import DafError


def check_threads(threads: int | None) -> None:
    """``--threads``: unset, or a whole number of at least 1."""
    if threads is not None and (isinstance(threads, bool) or threads < 1):
        raise DafError(f"--threads must be at least 1, got {threads}")


def check_seeds(first: int, episodes: int) -> None:
    """Episodes use env seeds first .. first + episodes - 1, which must lie in [0, 2^32)."""
    from daf.training.config import SEED_LIMIT

    if not 0 <= first or first + episodes > SEED_LIMIT:
        raise DafError(f"--seed must be an int in [0, 2^32 - episodes], got {first}")


def check_split_seeds(split: str, seed: int | None, episodes: int) -> int:
    """``daf eval``'s first seed: the split's first, or ``--seed``, which must keep the
    episodes within the validation seeds and is refused with ``--split test``."""
    from daf.training.seeds import SPLITS, VALIDATION

    if split not in SPLITS:
        raise DafError(f"--split must be one of {', '.join(SPLITS)}, got {split!r}")
    chosen = SPLITS[split]
    if seed is not None and chosen is not VALIDATION:
        raise DafError(f"--seed applies to --split validation only; the {split} seeds are "
                       f"fixed ({chosen.first}..)")
    first = chosen.first if seed is None else seed
    if not chosen.holds(first, episodes):
        raise DafError(f"--seed and --episodes must keep the episodes within the {split} "
                       f"seeds [{chosen.first}, {chosen.stop}), got seed {first} and "
                       f"{episodes} episodes")
    return first


def progress_bar(total: int | None, desc: str) -> Any:
    """A tqdm bar on stderr that turns itself off without a terminal (``total`` None:
    a count without an end)."""
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, disable=None, file=sys.stderr, leave=False)
