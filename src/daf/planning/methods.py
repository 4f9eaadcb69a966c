"""The planner each learning method plans with."""

from __future__ import annotations

from typing import cast

from daf.baselines.returns import ReturnPlanner
from daf.models.world_model import LatentModel, RewardModel
from daf.planning.config import PlannerConfig
from daf.planning.policy import Planner
from daf.planning.shooting import ShootingPlanner
from daf.skills.library import SkillLibrary


def make_planner(
    method: str, model: LatentModel, library: SkillLibrary, cfg: PlannerConfig
) -> Planner:
    """:class:`ShootingPlanner` (Eq. 6 scores) for "daf", :class:`ReturnPlanner` (predicted
    return) for "gc-planet"; both sample plans the same way with the same N and H."""
    if method == "daf":
        return ShootingPlanner(model, library, cfg)
    if method == "gc-planet":
        return ReturnPlanner(cast(RewardModel, model), library, cfg)
    raise ValueError(f"unknown method {method!r}; allowed: daf, gc-planet")
