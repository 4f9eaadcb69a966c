"""What the learner may know about a run's env (observation shape, skeleton lengths, the
same env as a checkpoint's); building it from its spec is :mod:`daf.envs.build`'s."""

from __future__ import annotations

from collections.abc import Mapping

from daf.envs.base import SkillEnv
from daf.envs.build import env_config_of, make_env
from daf.skills.library import SkillLibrary
from daf.training.config import ConfigError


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
