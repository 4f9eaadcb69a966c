"""Exploration that uses f_A: a uniformly random skill with the parameters f_A likes best.

Before the first successes the goal skill's affordance is (correctly) predicted near zero
in every state seen so far, so every goal-directed plan scores about the same and MPC
prefers plans made of skills that are always feasible (no-ops), which never reach new
states. An exploratory step therefore picks the discrete skill pi uniformly at random and,
among several uniformly sampled theta, executes the one f_A predicts most likely afforded.
Skills whose parameter windows are already learned then succeed when drawn, so progress
through a chain of preconditions needs lucky skill choices only, not lucky parameters.

The best of M draws sits where f_A peaks, which for a smooth f_A is near a corner of the
box, the same one every time; an outcome that no affordance label shows (where the beads
land) is then found only if it lies there. ``selection="afforded"`` (beyond the paper)
executes instead a uniformly random one of the draws f_A predicts afforded (the best if
none is), so exploration covers the whole region believed feasible. Measured on the
Kitchen runs' own states with 5 beans in the hopper and the mug held (``python
scripts/probe_explorer_params.py``), the best of 16 put the mug's opening under the
coffee spout in 0.03-0.06 of the draws against 0.16 for uniform parameters.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from daf.models.world_model import LatentModel, obs_array, obs_tensor
from daf.planning.config import EXPLORE_SELECTIONS
from daf.planning.policy import plan_action
from daf.skills.library import SkillLibrary


class AffordanceExplorer:
    """A uniformly random skill pi with one of ``samples_per_skill`` random theta: the one
    f_A likes best (``selection="best"``), or a uniformly random one of those f_A predicts
    afforded, f_A >= ``threshold`` (``"afforded"``; the best if there is none)."""

    def __init__(
        self,
        model: LatentModel,
        library: SkillLibrary,
        generator: torch.Generator,
        samples_per_skill: int = 16,
        selection: str = "best",
        threshold: float = 0.5,
    ) -> None:
        if selection not in EXPLORE_SELECTIONS:
            raise ValueError(f"selection must be one of {', '.join(EXPLORE_SELECTIONS)}, "
                             f"got {selection!r}")
        self.model = model
        self.num_skills = library.num_skills
        self.max_params = library.max_params
        self.param_mask = torch.from_numpy(library.param_mask())  # (S, P)
        self.generator = generator
        self.samples_per_skill = samples_per_skill
        self.selection = selection
        self.threshold = threshold

    @torch.inference_mode()
    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        skill = int(torch.randint(self.num_skills, (1,), generator=self.generator))
        x = obs_tensor(obs_array(dict(obs))).unsqueeze(0)  # uint8 frames stay uint8
        return {"skill": skill, "params": self.choose_params(x, skill)}

    @torch.inference_mode()
    def choose_params(self, x: torch.Tensor, skill: int) -> np.ndarray:
        """theta ``(P,)`` float32 for ``skill`` at the observation ``x`` ``(1, *obs_shape)``."""
        m = self.samples_per_skill
        z = self.model.encode(x).expand(m, -1)  # (M, D)
        skills = torch.full((m,), skill, dtype=torch.long)  # (M,)
        u = torch.rand(m, self.max_params, generator=self.generator)
        params = (2.0 * u - 1.0) * self.param_mask[skills]  # (M, P)
        logits = self.model.affordance_logits(z, skills, params)  # (M,)
        pick = int(logits.argmax())
        if self.selection == "afforded":
            afforded = torch.nonzero(torch.sigmoid(logits) >= self.threshold).flatten()
            if len(afforded) > 0:
                pick = int(afforded[torch.randint(len(afforded), (1,),
                                                  generator=self.generator)])
        return params[pick].numpy().astype(np.float32)  # type: ignore[no-any-return]


class FeasibleWalk:
    """Random skills filtered by the env's feasibility checker (seeding and exploration).

    Algorithm 1 asks ``env.skill_is_executable(pi, theta)`` before executing a skill; this
    explorer asks it of up to ``tries`` uniformly random proposals (pi, theta) and executes the
    first feasible one, a random walk through what can be done. Without it the seed data of
    Tool-Use holds no goal state at all (uniformly random skills reach none in 1000 episodes),
    and f_A has nothing to learn the goal affordances from; a feasible walk reaches the red
    goal in about 10% of episodes. The last ``record_rejected`` rejected proposals are returned
    under ``"rejected"`` so the collector can record them as infeasible attempts (the world is
    unchanged by them, exactly as by an infeasible step), which keeps negative affordance
    labels in the data.
    """

    def __init__(
        self,
        library: SkillLibrary,
        rng: np.random.Generator,
        is_feasible: Any,
        tries: int = 30,
        record_rejected: int = 2,
    ) -> None:
        self.library = library
        self.rng = rng
        self.is_feasible = is_feasible
        self.tries = tries
        self.record_rejected = record_rejected
        self.mask = library.param_mask()  # (S, P)

    def _propose(self) -> dict[str, Any]:
        skill = int(self.rng.integers(self.library.num_skills))
        params = self.rng.uniform(-1.0, 1.0, self.library.max_params) * self.mask[skill]
        return {"skill": skill, "params": params.astype(np.float32)}

    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        rejected: list[dict[str, Any]] = []
        action = self._propose()
        for _ in range(self.tries - 1):
            if self.is_feasible(action):
                break
            rejected.append(action)
            action = self._propose()
        keep = rejected[-self.record_rejected:] if self.record_rejected else []
        return {**action, "rejected": keep}


CHAIN_BELOW = 0.2
"""Predicted completion probability below which a task counts as not yet plannable (and at
or above which another task's goal is a stepping stone)."""


class SteppingStones:
    """Exploration through goals already learned: plan to other tasks' goals first.

    A long task whose goal no training episode has reached gives f_A no positive label for
    its goal skill, so every goal-directed plan scores about the same and neither MPC nor
    random exploration gets there (Tool-Use stack: feasible walks reach its goal in 0 of
    200 episodes, and 0 of 40 even when started from the red-on-target state). Its goal
    state often lies beyond the goal states of shorter tasks trained alongside it (red on
    the target is on the way to stacking blue on it).

    At the start of an episode whose own best plan is predicted to reach the goal with
    probability below :data:`CHAIN_BELOW` (:attr:`~daf.planning.shooting.Plan.confidence`), with
    probability ``prob`` the episode becomes a chain: the goals of the other training tasks
    the model believes it can reach from here (best plan at least :data:`CHAIN_BELOW`), in random
    order, then its own. At each step the planner plans for the first goal of the chain
    whose goal skill is not yet afforded (asked of the env's feasibility checker, as
    :class:`FeasibleWalk` does; goal skills are no-ops, so the check changes nothing), so the
    episode first does what the model already knows and explores from there (with the loop's
    epsilon steps mixed in as usual). Tasks solved confidently are never chained, and before
    any task is learned there are no stepping stones, so the loop then is Algorithm 1
    unchanged. Reached goals are not revisited; only the episode's
    own task ends it.

    ``lead_prob`` (default 0) chains episodes whose own task *is* plannable as well, with
    that probability: a blue episode that starts with red put on the target. Those episodes
    teach the shared skills (grasping the tool, poking blue out) from the states other
    tasks leave behind, which the long task passes through (stack: blue after red), while
    the task's own start state is what training episodes otherwise always begin from.
    With ``lead_prob = 0`` the random draws are exactly those of the chains alone.
    """

    def __init__(
        self,
        planner: Any,
        library: SkillLibrary,
        tasks: tuple[str, ...],
        is_feasible: Any,
        generator: torch.Generator,
        rng: np.random.Generator,
        prob: float,
        lead_prob: float = 0.0,
    ) -> None:
        self.planner = planner
        self.library = library
        self.tasks = tasks
        self.is_feasible = is_feasible
        self.generator = generator
        self.rng = rng
        self.prob = prob
        self.lead_prob = lead_prob
        self.chain: list[str] = []
        self.chained_episodes = 0
        """Episodes chained because their own task was not plannable yet."""
        self.led_episodes = 0
        """Episodes chained although their own task was plannable (``lead_prob``)."""
        self.last_confidence = 1.0
        """Predicted completion of the last plan chosen (for unsure exploration)."""

    def stats(self) -> dict[str, float]:
        """Episodes of the last collection chained behind other tasks' goals, for the log."""
        out: dict[str, float] = {}
        if self.prob > 0:
            out["chained_episodes"] = self.chained_episodes
        if self.lead_prob > 0:
            out["led_episodes"] = self.led_episodes
        return out

    def _goal_holds(self, task: str) -> bool:
        goal = self.library.goal_skill(task)
        return bool(self.is_feasible({"skill": goal,
                                      "params": np.zeros(self.library.max_params, np.float32)}))

    def begin_episode(self, obs: Mapping[str, Any]) -> None:
        """Decide whether this episode is a chain (called by the collector after reset)."""
        own = self.library.tasks[int(obs["task"])]
        self.chain = [own]
        others = [t for t in self.tasks if t != own]
        u = self.rng.random() if others else 1.0
        if u >= max(self.prob, self.lead_prob):
            return  # neither kind of chain this episode (decided before any planning)
        plannable = self._score(obs, own) >= CHAIN_BELOW
        if u >= (self.lead_prob if plannable else self.prob):
            return
        stones = [t for t in others if self._score(obs, t) >= CHAIN_BELOW]
        if not stones:
            return
        order = self.rng.permutation(len(stones))
        self.chain = [stones[int(i)] for i in order] + [own]
        if plannable:
            self.led_episodes += 1
        else:
            self.chained_episodes += 1

    def _score(self, obs: Mapping[str, Any], task: str) -> float:
        """Predicted completion probability of the best plan for ``task`` from ``obs``."""
        goal = self.library.goal_skill(task)
        return self.planner.plan(obs_array(dict(obs)), goal, self.generator).confidence

    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        if not self.chain:  # called without begin_episode: behave like plain MPC
            self.chain = [self.library.tasks[int(obs["task"])]]
        while len(self.chain) > 1 and self._goal_holds(self.chain[0]):
            self.chain.pop(0)
        goal = self.library.goal_skill(self.chain[0])
        plan = self.planner.plan(obs_array(dict(obs)), goal, self.generator)
        self.last_confidence = plan.confidence
        return plan_action(plan)
