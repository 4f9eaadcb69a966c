"""Building the env of a run and reading what the learner may know about it."""

from __future__ import annotations

from collections.abc import Mapping

from daf.envs.base import SkillEnv
from daf.envs.registry import make
from daf.skills.library import InvalidActionError
from daf.training.config import ConfigError, EnvConfig


def make_env(cfg: EnvConfig) -> SkillEnv:
    """``daf.make`` for an :class:`EnvConfig`; bad names raise :class:`ConfigError`."""
    try:
        return make(cfg.domain, task=cfg.task, step_budget=cfg.step_budget, **cfg.kwargs)
    except InvalidActionError as err:
        raise ConfigError(f"env: {err}") from None
    except TypeError as err:
        raise ConfigError(f"env.kwargs {sorted(cfg.kwargs)} not accepted by "
                          f"{cfg.domain!r}: {err}") from None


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
