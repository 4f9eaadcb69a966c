"""The env seed ranges, in one place: training, validation, calibration and test.

Every episode an env plays is reset with one integer seed, and the ranges below never
overlap, for any configuration ``daf.training.config.validate`` accepts:

* training: the loop draws its episodes' seeds uniformly from ``[0, loop.eval_seed)``
  (``Trainer._train_seeds``); archive returns reuse those seeds;
* validation: ``[1_000_000, 2_000_000)``. The in-loop evaluation (``loop.eval_seed``, by
  default its first seed, ``loop.eval_episodes`` of them), ``daf eval`` by default, and
  so every choice between variants made on those numbers;
* calibration: ``[2_000_000, 3_000_000)``, the calibration diagram's episodes
  (``daf.experiments.calibration``), a diagnostic;
* test: ``[3_000_000, 4_000_000)``, ``daf eval --split test`` only: the numbers of record,
  looked at once per final model and never used to choose anything.

``validate`` refuses a ``loop.eval_seed`` whose evaluation episodes (and so, as training
seeds lie below it, whose training episodes) would reach the test range.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SeedRange:
    """Env seeds ``first .. stop - 1``; an evaluation of ``n`` episodes uses the first n."""

    name: str
    first: int
    stop: int

    def __contains__(self, seed: object) -> bool:
        return isinstance(seed, int) and self.first <= seed < self.stop

    def holds(self, first: int, episodes: int) -> bool:
        """Whether seeds ``first .. first + episodes - 1`` all lie in this range."""
        return self.first <= first and first + episodes <= self.stop

    def seeds(self, episodes: int) -> list[int]:
        """The first ``episodes`` seeds of the range."""
        if not 0 < episodes <= self.stop - self.first:
            raise ValueError(f"{self.name} holds {self.stop - self.first} seeds, "
                             f"not {episodes}")
        return list(range(self.first, self.first + episodes))


VALIDATION = SeedRange("validation", 1_000_000, 2_000_000)
CALIBRATION = SeedRange("calibration", 2_000_000, 3_000_000)
TEST = SeedRange("test", 3_000_000, 4_000_000)

SPLITS: dict[str, SeedRange] = {"validation": VALIDATION, "test": TEST}
"""What ``daf eval --split`` picks from."""


def eval_seed_error(eval_seed: int, eval_episodes: int) -> str | None:
    """Why a run's in-loop evaluation seeds ``eval_seed .. eval_seed + eval_episodes - 1``
    (its training seeds lie below ``eval_seed``) would reach the test seeds, or None."""
    if eval_seed + eval_episodes > TEST.first:
        return (f"loop.eval_seed + loop.eval_episodes must be at most {TEST.first:_} (the "
                f"test seeds start there), got {eval_seed} + {eval_episodes}")
    return None
