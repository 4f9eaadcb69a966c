"""The agent interface the rollout loop drives: reset once per episode, then act per step."""

from __future__ import annotations

from typing import Any, Protocol

from daf.envs.base import SkillEnv


class Agent(Protocol):
    name: str

    def reset(self, env: SkillEnv, obs: dict[str, Any], info: dict[str, Any]) -> None:
        """Start an episode (the agent may keep a reference to ``env``)."""

    def act(self, obs: dict[str, Any], info: dict[str, Any]) -> dict[str, Any]:
        """The next action ``{"skill": int, "params": ndarray}``."""
