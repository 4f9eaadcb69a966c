"""Planning with learned models: shooting MPC (Algorithm 2), the return-maximising
GC-PlaNet planner, and policies."""

from daf.planning.config import PlannerConfig, PlannerConfigError
from daf.planning.policy import EpsilonExplore, PlannerPolicy, RandomSkillPolicy
from daf.planning.returns import ReturnPlanner, ReturnSamples
from daf.planning.shooting import Plan, PlanSamples, ShootingPlanner

__all__ = [
    "EpsilonExplore",
    "Plan",
    "PlanSamples",
    "PlannerConfig",
    "PlannerConfigError",
    "PlannerPolicy",
    "RandomSkillPolicy",
    "ReturnPlanner",
    "ReturnSamples",
    "ShootingPlanner",
]
