"""Planning with learned affordances: shooting MPC (Algorithm 2) and policies."""

from daf.planning.config import PlannerConfig, PlannerConfigError
from daf.planning.policy import EpsilonExplore, PlannerPolicy, RandomSkillPolicy
from daf.planning.shooting import Plan, PlanSamples, ShootingPlanner

__all__ = [
    "EpsilonExplore",
    "Plan",
    "PlanSamples",
    "PlannerConfig",
    "PlannerConfigError",
    "PlannerPolicy",
    "RandomSkillPolicy",
    "ShootingPlanner",
]
