"""daf: Deep Affordance Foresight (Xu et al., ICRA 2021) as a library."""

from daf.envs.registry import make, register_envs
from daf.skills.library import InvalidActionError, SkillLibrary, SkillSpec

__version__ = "0.1.0"
__all__ = ["InvalidActionError", "SkillLibrary", "SkillSpec", "make", "register_envs"]

register_envs()
