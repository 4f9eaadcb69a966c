"""Typed configuration of the shooting MPC planner (Algorithm 2)."""

from __future__ import annotations

from dataclasses import dataclass


class PlannerConfigError(ValueError):
    """A planner configuration field outside what is allowed (one-line message)."""


@dataclass(frozen=True)
class PlannerConfig:
    """Hyperparameters of PlanWithAffordance."""

    num_samples: int = 1000
    """N: plans sampled per decision."""
    horizon: int = 9
    """H: planning horizon, the longest plan (goal skill included) that is considered."""
    uniform_mix: float = 0.1
    """Probability mass mixed uniformly into f_pi when sampling skills (0 = pure f_pi)."""
    length_penalty: float = 0.02
    """Subtracted from log C per plan step, so that of two plans about equally likely to
    complete the shorter wins (0 = the paper's pure completion probability)."""

    def validate(self) -> None:
        """Raise :class:`PlannerConfigError` naming the first bad field."""
        for name in ("num_samples", "horizon"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise PlannerConfigError(f"planner.{name} must be a positive int, got {value!r}")
        if not 0.0 <= self.uniform_mix <= 1.0:
            raise PlannerConfigError(
                f"planner.uniform_mix must be in [0, 1], got {self.uniform_mix!r}"
            )
        if not self.length_penalty >= 0.0:
            raise PlannerConfigError(
                f"planner.length_penalty must be >= 0, got {self.length_penalty!r}"
            )
