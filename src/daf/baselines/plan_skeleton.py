"""The paper's plan-skeleton baseline: the ground-truth skill sequence, random parameters,
executed open loop (an infeasible step is not retried; the plan just moves on). Once the
skeleton is spent the agent keeps trying its goal skill until the step budget ends."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from daf.envs.base import SkillEnv


class PlanSkeletonAgent:
    name = "plan-skeleton"

    def __init__(self, skeletons: Mapping[str, tuple[str, ...]], seed: int = 0) -> None:
        self.skeletons = skeletons
        self.rng = np.random.default_rng(seed)
        self._plan: list[int] = []
        self._k = 0
        self._dim = 1

    def reset(self, env: SkillEnv, obs: dict[str, Any], info: dict[str, Any]) -> None:
        lib = env.library
        self._plan = [lib.index(n) for n in self.skeletons[info["task"]]]
        self._k = 0
        self._dim = lib.max_params

    def act(self, obs: dict[str, Any], info: dict[str, Any]) -> dict[str, Any]:
        skill = self._plan[min(self._k, len(self._plan) - 1)]
        self._k += 1
        params = self.rng.uniform(-1.0, 1.0, self._dim).astype(np.float32)
        return {"skill": skill, "params": params}
