from __future__ import annotations

import numpy as np
import pytest

import daf
from daf.planning.policy import plan_action
from daf.planning.shooting import Plan


def _plan(skills: tuple[int, ...]) -> Plan:
    params = np.linspace(-1, 1, 2 * len(skills), dtype=np.float32).reshape(len(skills), 2)
    return Plan(skill=skills[0], params=params[0], skills=skills, score=0.5, all_params=params)


def test_plan_action_names_the_second_step_only_when_asked() -> None:
    plan = _plan((3, 5, 9))
    action = plan_action(plan, follow_up=True)
    assert action["skill"] == 3 and action["then"]["skill"] == 5
    assert plan.all_params is not None
    np.testing.assert_array_equal(action["then"]["params"], plan.all_params[1])
    assert set(plan_action(plan)) == {"skill", "params"}
    # a plan that is the goal skill alone continues with nothing
    assert "then" not in plan_action(_plan((9,)), follow_up=True)


def test_the_action_without_follow_up_is_what_the_env_accepts() -> None:
    env = daf.make("synthetic", num_locks=3)
    lib = env.library
    plan = Plan(skill=0, params=np.zeros(lib.max_params, np.float32), skills=(0, 1),
                score=1.0, all_params=np.zeros((2, lib.max_params), np.float32))
    lib.validate(plan_action(plan))
    with pytest.raises(daf.InvalidActionError, match="with keys"):
        lib.validate(plan_action(plan, follow_up=True))
