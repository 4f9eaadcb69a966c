"""Env names, ``daf.make`` and the Gymnasium ids.

``daf.make("tool-use", task="red", obs="state")`` builds an env by its domain name; the same
envs are registered with Gymnasium as ``daf/ToolUse-v0`` etc. Registration happens when
:func:`register_envs` is called (``import daf`` does it), never as an import side effect of
the env modules themselves.

An env spec (``daf.make``'s first argument, ``EnvConfig.domain``, ``daf check-env
TARGET``) is one of

* a registered domain: ``"tool-use"``, ``"kitchen"``, ``"synthetic"``;
* a Gymnasium id whose env is a :class:`SkillEnv` (``"daf/ToolUse-v0"``, or one a user's
  package registered);
* an import path ``"package.module:Class"`` naming a :class:`SkillEnv` subclass; the module
  is imported with the current directory on ``sys.path`` (so ``examples.sorting.sorting_env:
  SortingEnv`` works from the repository root).
"""

from __future__ import annotations

import importlib
import os
import sys
from typing import Any

from daf.envs.base import SkillEnv
from daf.skills.library import InvalidActionError

#: domain name -> (module, class, gymnasium id, default task)
DOMAINS: dict[str, tuple[str, str, str, str]] = {
    "tool-use": ("daf.envs.tool_use", "ToolUseEnv", "daf/ToolUse-v0", "tool-use"),
    "kitchen": ("daf.envs.kitchen", "KitchenEnv", "daf/Kitchen-v0", "kitchen"),
    "synthetic": ("daf.envs.synthetic", "LockChainEnv", "daf/LockChain-v0", "chain"),
}


def _spec_error(spec: str, why: str) -> InvalidActionError:
    return InvalidActionError(
        f"env {spec!r}: {why}; an env is a registered domain ({', '.join(DOMAINS)}), a "
        "Gymnasium id of a daf SkillEnv, or an import path package.module:Class")


def _import_class(spec: str) -> type[SkillEnv]:
    """The SkillEnv subclass named by ``package.module:Class`` (cwd on sys.path)."""
    module_name, _, qualname = spec.partition(":")
    if not module_name or not qualname:
        raise _spec_error(spec, "an import path needs both parts, package.module:Class")
    if os.getcwd() not in sys.path and "" not in sys.path:
        sys.path.insert(0, os.getcwd())
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        if err.name is not None and (module_name == err.name
                                       or module_name.startswith(err.name + ".")):
            raise _spec_error(spec, f"no module named {err.name!r} (looked on sys.path and "
                                    "in the current directory)") from None
        raise  # the module exists but an import inside it failed: the user's traceback
    obj: Any = module
    for part in qualname.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            found = sorted(n for n, v in vars(module).items() if isinstance(v, type)
                           and issubclass(v, SkillEnv) and v is not SkillEnv)
            raise _spec_error(spec, f"module {module_name!r} has no {qualname!r}; its "
                                    f"SkillEnv classes: {', '.join(found) or 'none'}")
    if not (isinstance(obj, type) and issubclass(obj, SkillEnv)):
        raise _spec_error(spec, f"{qualname} is not a subclass of daf.envs.base.SkillEnv")
    return obj


def env_class(domain: str) -> type[SkillEnv]:
    """The class an env spec names (a Gymnasium id: the class of its entry point, where
    that is one)."""
    if domain in DOMAINS:
        module, cls, _, _ = DOMAINS[domain]
        return getattr(importlib.import_module(module), cls)  # type: ignore[no-any-return]
    if ":" in domain and "/" not in domain:
        return _import_class(domain)
    import gymnasium as gym

    if domain in gym.registry:
        entry = gym.registry[domain].entry_point
        if isinstance(entry, str):
            try:
                return _import_class(entry)
            except InvalidActionError:
                raise _spec_error(domain, f"its entry point {entry} is not a daf SkillEnv "
                                          "class") from None
        if isinstance(entry, type) and issubclass(entry, SkillEnv):
            return entry
        raise _spec_error(domain, "its Gymnasium entry point is not a SkillEnv class")
    raise InvalidActionError(
        f"unknown env {domain!r}; allowed: a registered domain ({', '.join(DOMAINS)}), a "
        "Gymnasium id of a daf SkillEnv, or an import path package.module:Class")


def make(domain: str, **kwargs: Any) -> SkillEnv:
    """Build the env of ``domain``, any env spec (``"tool-use"``, ``"daf/ToolUse-v0"``,
    ``"mypkg.envs:MyEnv"``); ``kwargs`` go to its constructor."""
    cls = env_class(domain)
    if domain in DOMAINS:
        kwargs.setdefault("task", DOMAINS[domain][3])
    else:
        import gymnasium as gym

        if domain in gym.registry:  # the registration's own kwargs, then ours
            kwargs = {**gym.registry[domain].kwargs, **kwargs}
    return cls(**kwargs)


def env_spec(env: SkillEnv) -> str:
    """The spec that names ``env``'s class: its domain name, else ``module:Class``."""
    cls = type(env)
    for name, (module, clsname, _, _) in DOMAINS.items():
        if cls.__module__ == module and cls.__qualname__ == clsname:
            return name
    return f"{cls.__module__}:{cls.__qualname__}"


def register_envs() -> None:
    """Register every domain with Gymnasium (idempotent)."""
    import gymnasium as gym

    for module, cls, gym_id, task in DOMAINS.values():
        if gym_id not in gym.registry:
            gym.register(id=gym_id, entry_point=f"{module}:{cls}", kwargs={"task": task})
