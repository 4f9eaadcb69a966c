"""Typed configuration of the shooting MPC planner (Algorithm 2)."""

from __future__ import annotations

from dataclasses import dataclass

EXPLORE_SELECTIONS = ("best", "afforded")
"""How the affordance explorer picks theta among its draws (:mod:`daf.planning.explore`)."""


class PlannerConfigError(ValueError):
    """A planner configuration field outside what is allowed (one-line message)."""


@dataclass(frozen=True)
class PlannerConfig:
    """Hyperparameters of PlanWithAffordance."""

    num_samples: int = 1000
    """N: plans sampled per decision. A decision costs about N / 1000 times as much as one
    with N = 1000 (``benchmarks/bench_num_samples.py``)."""
    horizon: int = 9
    """H: planning horizon, the longest plan (goal skill included) that is considered."""
    uniform_mix: float = 0.1
    """Probability mass mixed uniformly into f_pi when sampling skills (0 = pure f_pi)."""
    length_penalty: float = 0.02
    """Subtracted from log C per plan step, so that of two plans about equally likely to
    complete the shorter wins (0 = the paper's pure completion probability)."""
    param_proposal: float = 0.0
    """Share of the sampled plan steps whose parameters come from the model's learned
    proposal f_theta (``ModelConfig.param_bins``; beyond the paper): for each plan and
    position, with this probability theta is drawn bin by bin from f_theta(theta | z_i,
    pi_i) and uniformly within each bin, otherwise theta ~ U[-1, 1] as in the paper (0).
    The uniform share keeps every parameter reachable. The goal skills' parameters stay
    uniform. Needs a model with f_theta."""
    bound: bool = True
    """Branch and bound (beyond the paper; exact): :meth:`ShootingPlanner.plan` stops
    rolling a plan forward once none of its later candidates can outrank the best candidate
    found so far. log C never rises along a plan and the length penalty only grows, so after
    position i every later candidate of plan n ranks at most log prod_{j<=i} a_j -
    length_penalty (i + 2); a plan whose bound is below the best ranked candidate is dropped
    from the batch. The random draws are those of the full rollout, so the chosen plan is
    the same (up to the float rounding of smaller matrix products) at a fraction of the
    rows (``benchmarks/bench_planner.py``); the plan-score figures always roll out every
    plan."""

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
        if (isinstance(self.param_proposal, bool)
                or not isinstance(self.param_proposal, int | float)
                or not 0.0 <= self.param_proposal <= 1.0):
            raise PlannerConfigError(
                f"planner.param_proposal must be in [0, 1], got {self.param_proposal!r}")
        if not isinstance(self.bound, bool):
            raise PlannerConfigError(f"planner.bound must be true or false, got {self.bound!r}")
        if not self.length_penalty >= 0.0:
            raise PlannerConfigError(
                f"planner.length_penalty must be >= 0, got {self.length_penalty!r}"
            )
