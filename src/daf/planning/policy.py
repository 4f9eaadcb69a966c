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
with the first observation of every episode (see :func:`begin_episode`)."""


def begin_episode(policy: Policy, obs: Mapping[str, Any]) -> None:
    """Tell ``policy`` that a new episode starts at ``obs`` (if it wants to know)."""
    hook = getattr(policy, "begin_episode", None)
    if hook is not None:
        hook(obs)


class Planner(Protocol):
    """What MPC needs of a planner (:class:`~daf.planning.shooting.ShootingPlanner` for
    DAF, :class:`~daf.planning.returns.ReturnPlanner` for GC-PlaNet)."""

    def plan(self, obs: np.ndarray, goal: int, generator: torch.Generator) -> Plan:
        """The chosen plan from observation ``obs`` for the task of goal skill ``goal``."""
        ...


class PlannerPolicy:
    """MPC: replan with a :class:`Planner` at every step, execute the first skill."""

    def __init__(
        self, planner: Planner, library: SkillLibrary, generator: torch.Generator
    ) -> None:
        self.planner = planner
        self.library = library
        self.generator = generator

    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        goal = self.library.goal_skill(self.library.tasks[int(obs["task"])])
        plan = self.planner.plan(obs_array(dict(obs)), goal, self.generator)
        return {"skill": plan.skill, "params": plan.params}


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
    """With probability epsilon per step ask ``explore`` instead of ``policy``."""

    def __init__(
        self,
        policy: Policy,
        explore: Policy,
        epsilon: float,
        rng: np.random.Generator,
    ) -> None:
        self.policy = policy
        self.explore = explore
        self.epsilon = epsilon
        self.rng = rng

    def begin_episode(self, obs: Mapping[str, Any]) -> None:
        begin_episode(self.policy, obs)
        begin_episode(self.explore, obs)

    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        if self.epsilon > 0.0 and self.rng.random() < self.epsilon:
            return self.explore(obs)
        return self.policy(obs)
