from __future__ import annotations

from collections.abc import Callable, Iterator

import pytest

import daf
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
