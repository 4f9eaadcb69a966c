"""daf: Deep Affordance Foresight (Xu et al., ICRA 2021) as a library."""

from daf.quiet import import_pybullet_quietly

import_pybullet_quietly()  # before anything below imports pybullet

from daf.envs.checker import CheckResult, check_env  # noqa: E402
from daf.envs.registry import make, register_envs  # noqa: E402
from daf.skills.library import InvalidActionError, SkillLibrary, SkillSpec  # noqa: E402

__version__ = "0.1.0"
__all__ = ["CheckResult", "InvalidActionError", "SkillLibrary", "SkillSpec", "check_env", "make",
           "register_envs"]

register_envs()
