"""Every constructor argument, action field and call order a user can get wrong is refused
with one InvalidActionError line naming what is allowed."""

from __future__ import annotations

import numpy as np
import pytest

import daf
from daf.skills.library import InvalidActionError


@pytest.mark.parametrize("kwargs, message", [
    ({"step_budget": float("nan")}, "step_budget must be a positive int or None"),
    ({"step_budget": 2.5}, "step_budget must be a positive int or None, got 2.5"),
    ({"step_budget": True}, "step_budget must be a positive int or None, got True"),
    ({"step_budget": "10"}, "step_budget must be a positive int or None, got '10'"),
    ({"image_size": 100000}, r"image_size must be an int in \[16, 1024\], got 100000"),
    ({"image_size": 64.5}, r"image_size must be an int in \[16, 1024\], got 64.5"),
    ({"motion": "fast"}, "motion must be a daf.sim.motion.MotionConfig or None, got 'fast'"),
    ({"task": 3}, "task must be a str, got 3"),
])
def test_bad_constructor_arguments_are_one_line(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(InvalidActionError, match=message):
        daf.make("tool-use", **kwargs)


@pytest.mark.parametrize("domain", ["synthetic", "tool-use"])
def test_bad_params_and_call_order_are_one_line(domain: str) -> None:
    env = daf.make(domain)
    lib = env.library
    d = lib.max_params
    good = {"skill": 0, "params": np.zeros(d, np.float32)}
    with pytest.raises(InvalidActionError, match=r"step\(\) before reset\(\)"):
        env.step(good)
    with pytest.raises(InvalidActionError, match=r"is_feasible\(\) before reset\(\)"):
        env.is_feasible(good)
    env.reset(seed=0)
    for params in (["0.1"] * d, [1j] * d, [True] * d, "0" * d):
        with pytest.raises(InvalidActionError, match="must be real numbers"):
            env.step({"skill": 0, "params": params})
    with pytest.raises(InvalidActionError, match="reset options must be a dict"):
        env.reset(seed=0, options=["task"])  # type: ignore[arg-type]
    name = lib.names[0]
    with pytest.raises(InvalidActionError, match="contain NaN or infinite values"):
        lib.action(name, [float("nan")] * lib.skills[0].dim)
    with pytest.raises(InvalidActionError, match="skill index 99 out of range; allowed 0.."):
        lib.to_native(99, np.zeros(d))
    env.step(good)  # a well-formed action still goes through
    env.close()
    for call in (lambda: env.reset(seed=0), lambda: env.step(good),
                 lambda: env.is_feasible(good)):
        with pytest.raises(InvalidActionError, match="is closed; make a new env"):
            call()
    env.close()  # closing twice is harmless
