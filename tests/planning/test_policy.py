from __future__ import annotations

import numpy as np

import daf
from daf.planning.policy import plan_action
from daf.planning.shooting import Plan


def test_the_action_of_a_plan_is_what_the_env_accepts() -> None:
    env = daf.make("synthetic", num_locks=3)
    lib = env.library
    plan = Plan(skill=0, params=np.zeros(lib.max_params, np.float32), skills=(0, 1),
                score=1.0, all_params=np.zeros((2, lib.max_params), np.float32))
    lib.validate(plan_action(plan))
