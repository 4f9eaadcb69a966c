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
