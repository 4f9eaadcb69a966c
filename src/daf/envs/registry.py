"""Env names, ``daf.make`` and the Gymnasium ids.

``daf.make("tool-use", task="red", obs="state")`` builds an env by its domain name; the same
envs are registered with Gymnasium as ``daf/ToolUse-v0`` etc. Registration happens when
:func:`register_envs` is called (``import daf`` does it), never as an import side effect of
the env modules themselves.
"""

from __future__ import annotations

import importlib
from typing import Any

from daf.envs.base import SkillEnv
from daf.skills.library import InvalidActionError

#: domain name -> (module, class, gymnasium id, default task)
DOMAINS: dict[str, tuple[str, str, str, str]] = {
    "tool-use": ("daf.envs.tool_use", "ToolUseEnv", "daf/ToolUse-v0", "tool-use"),
    "kitchen": ("daf.envs.kitchen", "KitchenEnv", "daf/Kitchen-v0", "kitchen"),
    "synthetic": ("daf.envs.synthetic", "LockChainEnv", "daf/LockChain-v0", "chain"),
}


def env_class(domain: str) -> type[SkillEnv]:
    if domain not in DOMAINS:
        raise InvalidActionError(f"unknown env {domain!r}; allowed: {', '.join(DOMAINS)}")
    module, cls, _, _ = DOMAINS[domain]
    return getattr(importlib.import_module(module), cls)  # type: ignore[no-any-return]


def make(domain: str, **kwargs: Any) -> SkillEnv:
    """Build the env of ``domain`` (``"tool-use"``, ``"synthetic"``, ...)."""
    cls = env_class(domain)
    kwargs.setdefault("task", DOMAINS[domain][3])
    return cls(**kwargs)


def register_envs() -> None:
    """Register every domain with Gymnasium (idempotent)."""
    import gymnasium as gym

    for module, cls, gym_id, task in DOMAINS.values():
        if gym_id not in gym.registry:
            gym.register(id=gym_id, entry_point=f"{module}:{cls}", kwargs={"task": task})
