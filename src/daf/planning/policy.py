"""Policies mapping an env observation to a skill action."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol

import numpy as np
import torch

from daf.models.world_model import obs_array
from daf.planning.shooting import Plan
from daf.skills.library import SkillLibrary

Policy = Callable[[Mapping[str, Any]], dict[str, Any]]
"""Maps an env observation to an action ``{"skill": int, "params": (P,) float32}``. A policy
that keeps per-episode state may also have ``begin_episode(obs)``, which the collector calls
with the first observation of every episode (see :func:`begin_episode`). For the training
collector an action may carry one more entry, which it pops before stepping the env:
``"rejected"`` (proposals found infeasible, see :class:`~daf.planning.explore.FeasibleWalk`)."""


def plan_action(plan: Plan) -> dict[str, Any]:
    """The env action of a plan's first step."""
    return {"skill": plan.skill, "params": plan.params}


def begin_episode(policy: Policy, obs: Mapping[str, Any]) -> None:
    """Tell ``policy`` that a new episode starts at ``obs`` (if it wants to know)."""
    hook = getattr(policy, "begin_episode", None)
    if hook is not None:
        hook(obs)


class Planner(Protocol):
    """What MPC needs of a planner (:class:`~daf.planning.shooting.ShootingPlanner` for
    DAF, :class:`~daf.baselines.returns.ReturnPlanner` for GC-PlaNet)."""

    def plan(self, obs: np.ndarray, goal: int, generator: torch.Generator) -> Plan:
        """The chosen plan from observation ``obs`` for the task of goal skill ``goal``."""
        ...


class PlannerPolicy:
    """MPC: replan with a :class:`Planner` at every step, execute the first skill."""

    def __init__(
        self, planner: Planner, library: SkillLibrary, generator: torch.Generator,
    ) -> None:
        self.planner = planner
        self.library = library
        self.generator = generator
        self.last_confidence = 1.0
        """Predicted completion of the last plan chosen (:attr:`Plan.confidence`)."""

    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        goal = self.library.goal_skill(self.library.tasks[int(obs["task"])])
        plan = self.planner.plan(obs_array(dict(obs)), goal, self.generator)
        self.last_confidence = plan.confidence
        return plan_action(plan)


class RandomSkillPolicy:
    """Uniformly random skill with uniform parameters (seeding data, epsilon exploration)."""

    def __init__(self, library: SkillLibrary, rng: np.random.Generator) -> None:
        self.library = library
        self.rng = rng
        self.mask = library.param_mask()  # (S, P)

    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        skill = int(self.rng.integers(self.library.num_skills))
        params = self.rng.uniform(-1.0, 1.0, self.library.max_params) * self.mask[skill]
        return {"skill": skill, "params": params.astype(np.float32)}


class EpsilonExplore:
    """With probability epsilon per step ask ``explore`` instead of ``policy``.

    Unsure exploration (``unsure_below`` > 0, beyond the paper): otherwise, if the plan the
    policy chose is predicted to reach the goal with probability below ``unsure_below``
    (its ``last_confidence``, which :class:`PlannerPolicy` and
    :class:`~daf.planning.explore.SteppingStones` keep), ``unsure_explore`` (by default
    ``explore``) takes the step instead with probability ``unsure_epsilon``. With
    ``unsure_below = 0`` the random draws are exactly those of plain epsilon exploration.
    """

    def __init__(
        self,
        policy: Policy,
        explore: Policy,
        epsilon: float,
        rng: np.random.Generator,
        unsure_below: float = 0.0,
        unsure_epsilon: float = 0.0,
        unsure_explore: Policy | None = None,
    ) -> None:
        self.policy = policy
        self.explore = explore
        self.unsure_explore = explore if unsure_explore is None else unsure_explore
        self.epsilon = epsilon
        self.rng = rng
        self.unsure_below = unsure_below
        self.unsure_epsilon = unsure_epsilon
        self.unsure_steps = 0
        """Steps handed to ``explore`` because the policy was unsure."""

    def stats(self) -> dict[str, float]:
        """Steps of the last collection explored because the plan was unsure, for the log
        (none when unsure exploration is off)."""
        return {"unsure_steps": self.unsure_steps} if self.unsure_below > 0 else {}

    def begin_episode(self, obs: Mapping[str, Any]) -> None:
        begin_episode(self.policy, obs)
        begin_episode(self.explore, obs)
        if self.unsure_explore is not self.explore:
            begin_episode(self.unsure_explore, obs)

    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        if self.epsilon > 0.0 and self.rng.random() < self.epsilon:
            return self.explore(obs)
        action = self.policy(obs)
        if (self.unsure_below > 0.0
                and getattr(self.policy, "last_confidence", 1.0) < self.unsure_below
                and self.rng.random() < self.unsure_epsilon):
            self.unsure_steps += 1
            return self.unsure_explore(obs)
        return action
