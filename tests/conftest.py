from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence

import numpy as np
import pytest

import daf
from daf.envs.base import SkillEnv
from daf.envs.tool_use import ToolUseEnv


@pytest.fixture
def tool_env() -> Iterator[ToolUseEnv]:
    env = daf.make("tool-use", task="red")
    assert isinstance(env, ToolUseEnv)
    yield env
    env.close()



CountCalls = Callable[[object, str], list[int]]


@pytest.fixture
def count_calls(monkeypatch: pytest.MonkeyPatch) -> CountCalls:
    """``count_calls(module, name)`` wraps ``module.name`` so that every call appends to the
    list it returns (and still runs the real function)."""

    def wrap(module: object, name: str) -> list[int]:
        real = getattr(module, name)
        calls: list[int] = []

        def counted(*args: object, **kwargs: object) -> object:
            calls.append(1)
            return real(*args, **kwargs)

        monkeypatch.setattr(module, name, counted)
        return calls

    return wrap


@pytest.fixture
def evaluated_planners(monkeypatch: pytest.MonkeyPatch) -> list[object]:
    """The planners that greedy evaluations run, in order: every call of
    ``evaluate_planner`` (through ``daf.training.evaluate`` or the loop's import of it) is
    recorded here and still runs the real function."""
    import importlib

    # the package re-exports the function evaluate, which shadows the module of that name
    evaluate_module = importlib.import_module("daf.training.evaluate")
    real = evaluate_module.evaluate_planner
    planners: list[object] = []

    def recorded(planner: object, *args: object, **kwargs: object) -> object:
        planners.append(planner)
        return real(planner, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(evaluate_module, "evaluate_planner", recorded)
    monkeypatch.setattr(importlib.import_module("daf.training.loop"), "evaluate_planner",
                        recorded)
    return planners


StateTrace = Callable[[SkillEnv, int, Sequence[tuple[str, Sequence[float] | None]]], np.ndarray]


@pytest.fixture
def state_trace() -> StateTrace:
    """``state_trace(env, seed, steps)``: the state vectors of a reset with ``seed`` and of
    every named skill stepped after it with its native parameters, ``(len(steps) + 1, dim)``."""

    def trace(env: SkillEnv, seed: int,
              steps: Sequence[tuple[str, Sequence[float] | None]]) -> np.ndarray:
        obs, _ = env.reset(seed=seed)
        out = [obs["state"]]
        for name, native in steps:
            obs, *_ = env.step(env.library.action(name, native))
            out.append(obs["state"])
        return np.stack(out)

    return trace
