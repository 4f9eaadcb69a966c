"""Building the env of a run and reading what the learner may know about it."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import replace

from daf.envs.base import SkillEnv
from daf.envs.registry import env_spec, make
from daf.skills.library import InvalidActionError, SkillLibrary
from daf.training.config import ConfigError, EnvConfig


def make_env(cfg: EnvConfig) -> SkillEnv:
    """The env of an :class:`EnvConfig`, ``cfg.domain`` any env spec (a registered domain,
    a Gymnasium id or ``package.module:Class``, :mod:`daf.envs.registry`), built with
    ``task=``, ``step_budget=`` and ``cfg.kwargs``; bad specs and arguments raise
    :class:`ConfigError`."""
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


def _describe(library: SkillLibrary, shape: tuple[int, ...]) -> str:
    names = library.names
    shown = ", ".join(names[:6]) + (f", ... ({len(names)})" if len(names) > 6 else "")
    return f"skills [{shown}], tasks [{', '.join(library.tasks)}], observations {shape}"


def check_same_env(what: str, library: SkillLibrary, shape: tuple[int, ...], env: SkillEnv,
                   spec: str) -> None:
    """Refuse, in one line naming both, an env whose skill library or observation shape is
    not the one ``what`` (a checkpoint) was trained on."""
    mine = obs_shape(env)
    if library.describe() == env.library.describe() and tuple(shape) == mine:
        return
    if library.names == env.library.names and library.tasks == env.library.tasks \
            and tuple(shape) == mine:
        detail = "the same skill names with other parameter boxes or goal skills"
        raise ConfigError(f"{what} was trained on another env than {spec}: {detail}")
    raise ConfigError(f"{what} was trained on an env with {_describe(library, tuple(shape))}; "
                      f"{spec} has {_describe(env.library, mine)}")


def obs_shape(env: SkillEnv) -> tuple[int, ...]:
    """Shape of the observation array the encoder reads ("state", else "image")."""
    space = env.observation_space
    key = "state" if "state" in space.spaces else "image"  # type: ignore[attr-defined]
    return tuple(space[key].shape)  # type: ignore[index]


def skeleton_lengths(env: SkillEnv, task: str) -> dict[str, int]:
    """Lengths of the ground-truth skeletons of ``task``'s members, where the env knows them.

    Envs may expose ``skeletons: Mapping[task, tuple[skill name, ...]]``; the learner uses
    them only to reject a planning horizon that could never reach the goal.
    """
    skeletons = getattr(env, "skeletons", None)
    if not isinstance(skeletons, Mapping):
        return {}
    members = env.task_mixtures.get(task, (task,))
    return {t: len(skeletons[t]) for t in members if t in skeletons}


__all__ = ["check_same_env", "env_config_of", "make_env", "obs_shape", "skeleton_lengths"]
