"""Policies mapping an env observation to a skill action."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol

import numpy as np
import torch

from daf.models.world_model import obs_array
from daf.planning.config import PlannerConfigError
from daf.planning.history import EpisodeHistory, observe_step
from daf.planning.shooting import Plan
from daf.skills.library import SkillLibrary

Policy = Callable[[Mapping[str, Any]], dict[str, Any]]
"""Maps an env observation to an action ``{"skill": int, "params": (P,) float32}``. A policy
that keeps per-episode state may also have ``begin_episode(obs)``, which the collector calls
with the first observation of every episode (see :func:`begin_episode`). For the training
collector an action may carry two more entries, which it pops before stepping the env:
``"rejected"`` (proposals found infeasible, see :class:`~daf.planning.explore.FeasibleWalk`)
and ``"then"`` (the step its plan continues with, see :func:`plan_action`)."""


def plan_action(plan: Plan, follow_up: bool = False) -> dict[str, Any]:
    """The env action of a plan's first step; with ``follow_up`` and a plan of two or more
    steps, also the second step under ``"then"``, for the collector to probe once the first
    is done (:class:`~daf.training.collector.SerialCollector`, follow-up probes)."""
    action: dict[str, Any] = {"skill": plan.skill, "params": plan.params}
    if follow_up and len(plan.skills) > 1 and plan.all_params is not None:
        action["then"] = {"skill": int(plan.skills[1]),
                          "params": np.asarray(plan.all_params[1], dtype=np.float32)}
    return action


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


def history_of(planner: Any) -> EpisodeHistory:
    """The episode history a policy keeps for ``planner`` (``cfg.history_steps`` of its
    planner config; 0, none, for a planner without one)."""
    steps = int(getattr(getattr(planner, "cfg", None), "history_steps", 0))
    if steps and not hasattr(planner, "history_state"):
        raise PlannerConfigError(f"planner.history_steps={steps} needs DAF's shooting "
                                 f"planner; {type(planner).__name__} plans from the "
                                 "observation only (use 0)")
    return EpisodeHistory(steps)


class PlannerPolicy:
    """MPC: replan with a :class:`Planner` at every step, execute the first skill.

    ``follow_up`` adds the plan's second step under ``"then"`` (:func:`plan_action`); only
    the training collector understands it, so it is off for actions that go to an env.
    """

    def __init__(
        self, planner: Planner, library: SkillLibrary, generator: torch.Generator,
        follow_up: bool = False,
    ) -> None:
        self.planner = planner
        self.library = library
        self.generator = generator
        self.follow_up = follow_up
        self.last_confidence = 1.0
        """Predicted completion of the last plan chosen (:attr:`Plan.confidence`)."""
        self.history = history_of(planner)
        """What ``planner.history_steps`` > 0 plans from (:mod:`daf.planning.history`)."""

    def begin_episode(self, obs: Mapping[str, Any]) -> None:
        self.history.begin(obs)

    def observe_step(self, before: np.ndarray, action: Mapping[str, Any], feasible: bool,
                     after: np.ndarray) -> None:
        self.history.observe(before, action, feasible, after)

    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        goal = self.library.goal_skill(self.library.tasks[int(obs["task"])])
        plan = self.history.plan(self.planner, obs_array(dict(obs)), goal, self.generator)
        self.last_confidence = plan.confidence
        return plan_action(plan, self.follow_up)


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

    def begin_episode(self, obs: Mapping[str, Any]) -> None:
        begin_episode(self.policy, obs)
        begin_episode(self.explore, obs)
        if self.unsure_explore is not self.explore:
            begin_episode(self.unsure_explore, obs)

    def observe_step(self, before: np.ndarray, action: Mapping[str, Any], feasible: bool,
                     after: np.ndarray) -> None:
        """Every step, whoever chose it, goes to the wrapped policies (the planner's history
        holds the explorer's steps too)."""
        for p in {id(p): p for p in (self.policy, self.explore, self.unsure_explore)}.values():
            observe_step(p, before, action, feasible, after)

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
