"""A trained DAF model planning with affordances (Algorithm 2), as an :class:`Agent`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from daf.envs.base import SkillEnv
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
        self.obs_shape = policy_file.obs_shape
        self.model = load_model(policy_file)
        self.planner_cfg = planner or self.config.planner
        self.planner = make_planner(self.config.method, self.model, self.library,
                                    self.planner_cfg)
        self.seed = seed
        self.episodes = policy_file.episodes
        """Episodes collected when the model was saved."""
        self.policy = PlannerPolicy(self.planner, self.library,
                                    torch.Generator().manual_seed(seed))

    def reset(self, env: SkillEnv, obs: dict[str, Any], info: dict[str, Any]) -> None:
        if env.library.describe() != self.library.describe():
            from daf.errors import DafError

            raise DafError("the checkpoint was trained on an env with another skill library")

    def act(self, obs: dict[str, Any], info: dict[str, Any]) -> dict[str, Any]:
        with torch.no_grad():
            return self.policy(obs)
