"""Building a run's env from its :class:`~daf.training.config.EnvConfig` (a registered
domain, a Gymnasium id or ``package.module:Class``), and the config that builds an env
object again: the one place the learner's side reaches the registry of domains."""

from __future__ import annotations

import json
from dataclasses import replace
from typing import TYPE_CHECKING

from daf.envs.base import SkillEnv
from daf.envs.registry import env_spec, make
from daf.skills.library import InvalidActionError

if TYPE_CHECKING:
    from daf.training.config import EnvConfig


def make_env(cfg: EnvConfig) -> SkillEnv:
    """The env of an :class:`EnvConfig`, ``cfg.domain`` any env spec (a registered domain,
    a Gymnasium id or ``package.module:Class``, :mod:`daf.envs.registry`), built with
    ``task=``, ``step_budget=`` and ``cfg.kwargs``; bad specs and arguments raise
    :class:`ConfigError`."""
    from daf.training.config import ConfigError
    try:
        env = make(cfg.domain, task=cfg.task, step_budget=cfg.step_budget, **cfg.kwargs)
    except InvalidActionError as err:
        raise ConfigError(f"env: {err}") from None
    except TypeError as err:
        if "argument" not in str(err):
            raise
        raise ConfigError(f"env.kwargs {json.dumps(cfg.kwargs)} not accepted by "
                          f"{cfg.domain!r}: {err}") from None
    if not isinstance(env, SkillEnv):
        raise ConfigError(f"env {cfg.domain!r} built a {type(env).__name__}, not a daf "
                          "SkillEnv")
    return env


def env_config_of(env: SkillEnv, cfg: EnvConfig) -> EnvConfig:
    """The :class:`EnvConfig` that builds ``env`` again (its spec and constructor
    arguments), for a run given an env object; ``cfg.task`` must be the task ``env`` was
    built for. Raises :class:`ConfigError` in one line where it cannot be."""
    from daf.training.config import ConfigError
    if cfg.task not in env.task_names:
        raise ConfigError(f"env.task {cfg.task!r} is not a task of {type(env).__name__}; "
                          f"its tasks: {', '.join(env.task_names)} (set cfg.env.task)")
    if env.task_name != cfg.task:
        raise ConfigError(f"the env object was built for task {env.task_name!r} but "
                          f"env.task is {cfg.task!r}; make them agree")
    spec = env_spec(env)
    if spec.startswith("__main__:"):
        raise ConfigError(f"{type(env).__name__} is defined in __main__, so daf eval and "
                          "--resume could not import it; define it in a module and import it")
    args = env.constructor_args()
    args.pop("task", None)
    budget = args.pop("step_budget", None)
    bad = [k for k, v in args.items() if not isinstance(v, int | float | str | bool)]
    if bad:
        raise ConfigError(f"env argument {bad[0]}={args[bad[0]]!r} is not an int, float, str "
                          f"or bool, so the run's config could not build {spec} again")
    return replace(cfg, domain=spec, step_budget=budget, kwargs=args)
