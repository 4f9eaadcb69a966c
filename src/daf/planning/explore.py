"""Exploration that uses f_A: a uniformly random skill with the parameters f_A likes best.

Before the first successes the goal skill's affordance is (correctly) predicted near zero
in every state seen so far, so every goal-directed plan scores about the same and MPC
prefers plans made of skills that are always feasible (no-ops), which never reach new
states. An exploratory step therefore picks the discrete skill pi uniformly at random and,
among several uniformly sampled theta, executes the one f_A predicts most likely afforded.
Skills whose parameter windows are already learned then succeed when drawn, so progress
through a chain of preconditions needs lucky skill choices only, not lucky parameters.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from daf.models.world_model import LatentModel, obs_array, obs_tensor
from daf.skills.library import SkillLibrary


class AffordanceExplorer:
    """A uniformly random skill pi with the best of ``samples_per_skill`` random theta."""

    def __init__(
        self,
        model: LatentModel,
        library: SkillLibrary,
        generator: torch.Generator,
        samples_per_skill: int = 16,
    ) -> None:
        self.model = model
        self.num_skills = library.num_skills
        self.max_params = library.max_params
        self.param_mask = torch.from_numpy(library.param_mask())  # (S, P)
        self.generator = generator
        self.samples_per_skill = samples_per_skill

    @torch.inference_mode()
    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        m = self.samples_per_skill
        skill = int(torch.randint(self.num_skills, (1,), generator=self.generator))
        x = obs_tensor(obs_array(dict(obs))).unsqueeze(0)  # uint8 frames stay uint8
        z = self.model.encode(x).expand(m, -1)  # (M, D)
        skills = torch.full((m,), skill, dtype=torch.long)  # (M,)
        u = torch.rand(m, self.max_params, generator=self.generator)
        params = (2.0 * u - 1.0) * self.param_mask[skills]  # (M, P)
        best = int(self.model.affordance_logits(z, skills, params).argmax())
        return {"skill": skill, "params": params[best].numpy().astype(np.float32)}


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
