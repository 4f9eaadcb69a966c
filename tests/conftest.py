from __future__ import annotations

from collections.abc import Iterator

import pytest

import daf
from daf.envs.tool_use import ToolUseEnv


@pytest.fixture
def tool_env() -> Iterator[ToolUseEnv]:
    env = daf.make("tool-use", task="red")
    assert isinstance(env, ToolUseEnv)
    yield env
    env.close()
