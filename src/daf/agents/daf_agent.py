"""A trained DAF model planning with affordances (Algorithm 2), as an :class:`Agent`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch

from daf.envs.base import SkillEnv
from daf.models.world_model import obs_array
from daf.planning.config import PlannerConfig
from daf.planning.methods import make_planner
from daf.planning.policy import PlannerPolicy
from daf.training.checkpoint import load_policy
from daf.training.evaluate import load_model


class DAFAgent:
    """Receding-horizon MPC with a learned model; deterministic given ``seed``."""

    name = "daf"

    def __init__(self, checkpoint: Path, seed: int = 0,
                 planner: PlannerConfig | None = None) -> None:
        policy_file = load_policy(checkpoint)
        self.config = policy_file.config
        self.library = policy_file.library
        self.model = load_model(policy_file)
        self.planner_cfg = planner or self.config.planner
        self.planner = make_planner(self.config.method, self.model, self.library,
                                    self.planner_cfg)
        self.seed = seed
        self.episodes = policy_file.episodes
        """Episodes collected when the model was saved."""
        self.policy = PlannerPolicy(self.planner, self.library,
                                    torch.Generator().manual_seed(seed))
        self._last: tuple[np.ndarray, dict[str, Any]] | None = None
        """The observation and action of the step chosen last (history planning only)."""

    def reset(self, env: SkillEnv, obs: dict[str, Any], info: dict[str, Any]) -> None:
        if env.library.describe() != self.library.describe():
            from daf.errors import DafError

            raise DafError("the checkpoint was trained on an env with another skill library")
        self.policy.begin_episode(obs)
        self._last = None

    def act(self, obs: dict[str, Any], info: dict[str, Any]) -> dict[str, Any]:
        if self._last is not None and "feasible" in info:  # how the last step chosen went
            self.policy.observe_step(*self._last, bool(info["feasible"]), obs_array(obs))
        with torch.no_grad():
            action = self.policy(obs)
        if self.policy.history.steps:
            self._last = (np.array(obs_array(obs), copy=True), action)
        return action
