"""Planning with learned models: shooting MPC (Algorithm 2), exploration and policies (the
GC-PlaNet return planner is in :mod:`daf.baselines.returns`)."""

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
