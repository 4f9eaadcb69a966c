"""The skill-library description: what a learner needs to know about an env's skills.

A *skill* in the paper's sense is a pair (pi, theta): a discrete, object-centric choice
``pi = (skill type, object)`` and continuous parameters ``theta`` from a box. An env offers a
:class:`SkillLibrary` listing every discrete choice with its box, which choices are goal
skills and for which task. A learner written against this description (and nothing else of
the env) learns on any env that offers one.

Actions carry parameters *normalised* to ``[-1, 1]``: ``params`` has ``max_params`` entries;
skill ``i`` reads its first ``skills[i].dim`` entries and ignores the rest. Use
:meth:`SkillLibrary.to_native` / :meth:`SkillLibrary.from_native` to convert to and from the
skill's own units (metres, radians).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from daf.errors import DafError


class InvalidActionError(DafError):
    """An action that does not fit the env's skill library (never reaches the physics)."""


@dataclass(frozen=True)
class SkillSpec:
    """One discrete skill choice pi = (skill type, object) with its parameter box."""

    skill_type: str
    """The parameterised skill, e.g. ``"grasp"``."""
    obj: str
    """The object the skill is centred on, e.g. ``"tool"``."""
    low: tuple[float, ...] = ()
    """Lower bounds of theta in native units (one entry per parameter)."""
    high: tuple[float, ...] = ()
    """Upper bounds of theta in native units."""
    param_names: tuple[str, ...] = ()
    """A short name per parameter, for plots and docs."""
    goal_for: tuple[str, ...] = ()
    """Tasks whose goal is "this skill is afforded"; non-empty means a no-op goal skill."""

    def __post_init__(self) -> None:
        if len(self.low) != len(self.high) or len(self.low) != len(self.param_names):
            raise ValueError(f"{self.name}: low, high and param_names must have equal length")
        if any(lo > hi for lo, hi in zip(self.low, self.high, strict=True)):
            raise ValueError(f"{self.name}: every low bound must be <= its high bound")

    @property
    def name(self) -> str:
        return f"{self.skill_type}({self.obj})"

    @property
    def dim(self) -> int:
        return len(self.low)

    @property
    def is_goal(self) -> bool:
        return bool(self.goal_for)


@dataclass(frozen=True)
class SkillLibrary:
    """The discrete skill choices of an env, their parameter boxes, tasks and goal skills."""

    skills: tuple[SkillSpec, ...]
    tasks: tuple[str, ...]
    _index: Mapping[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        index = {s.name: i for i, s in enumerate(self.skills)}
        if len(index) != len(self.skills):
            raise ValueError("skill names must be unique")
        object.__setattr__(self, "_index", index)
        for task in self.tasks:
            goals = [s.name for s in self.skills if task in s.goal_for]
            if len(goals) != 1:
                raise ValueError(f"task {task!r} needs exactly one goal skill, has {goals}")

    # ----------------------------------------------------------------- lookup
    @property
    def num_skills(self) -> int:
        return len(self.skills)

    @property
    def max_params(self) -> int:
        return max((s.dim for s in self.skills), default=0) or 1

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.skills)

    def index(self, name: str) -> int:
        """Index of a skill by its name ``"type(object)"``."""
        try:
            return self._index[name]
        except KeyError:
            raise InvalidActionError(
                f"unknown skill {name!r}; allowed: {', '.join(self.names)}"
            ) from None

    def task_index(self, task: str) -> int:
        try:
            return self.tasks.index(task)
        except ValueError:
            raise InvalidActionError(
                f"unknown task {task!r}; allowed: {', '.join(self.tasks)}"
            ) from None

    def goal_skill(self, task: str) -> int:
        """Index of the goal skill whose affordance set is the goal set of ``task``."""
        self.task_index(task)
        return next(i for i, s in enumerate(self.skills) if task in s.goal_for)

    def param_mask(self) -> np.ndarray:
        """``(num_skills, max_params)`` float mask: 1 where skill i uses parameter j."""
        mask = np.zeros((self.num_skills, self.max_params), dtype=np.float32)
        for i, s in enumerate(self.skills):
            mask[i, : s.dim] = 1.0
        return mask

    # ------------------------------------------------------------ conversion
    def to_native(self, skill: int, params: np.ndarray) -> np.ndarray:
        """Map normalised ``[-1, 1]`` parameters of ``skill`` to its native box."""
        s = self.skills[self._skill_index(skill)]
        lo, hi = np.asarray(s.low, dtype=np.float64), np.asarray(s.high, dtype=np.float64)
        u = np.asarray(params, dtype=np.float64)[: s.dim]
        return lo + (u + 1.0) * 0.5 * (hi - lo)

    def _skill_index(self, skill: Any) -> int:
        if isinstance(skill, bool) or not isinstance(skill, int | np.integer) or not (
                0 <= int(skill) < self.num_skills):
            raise InvalidActionError(f"skill index {skill!r} out of range; allowed "
                                     f"0..{self.num_skills - 1} ({', '.join(self.names)})")
        return int(skill)

    def from_native(self, skill: int, native: Sequence[float] | np.ndarray) -> np.ndarray:
        """Map native parameters of ``skill`` to a full normalised ``params`` vector."""
        s = self.skills[self._skill_index(skill)]
        kind = np.asarray(native).dtype.kind if not isinstance(native, str) else "U"
        if kind not in "iuf":
            raise InvalidActionError(f"{s.name}'s native parameters must be real numbers, "
                                     f"got {native!r}")
        x = np.asarray(native, dtype=np.float64)
        if x.shape != (s.dim,):
            raise InvalidActionError(f"{s.name} takes {s.dim} native parameters, got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise InvalidActionError(f"{s.name}'s native parameters contain NaN or infinite "
                                     f"values: {x.tolist()}")
        lo, hi = np.asarray(s.low), np.asarray(s.high)
        span = np.where(hi > lo, hi - lo, 1.0)
        u = np.where(hi > lo, 2.0 * (x - lo) / span - 1.0, 0.0)
        if np.any(np.abs(u) > 1.0 + 1e-9):
            raise InvalidActionError(
                f"{s.name} parameters {x.tolist()} outside the box "
                f"low={list(s.low)} high={list(s.high)}"
            )
        out = np.zeros(self.max_params, dtype=np.float32)
        out[: s.dim] = np.clip(u, -1.0, 1.0)
        return out

    def action(
        self, name: str, native: Sequence[float] | np.ndarray | None = None
    ) -> dict[str, Any]:
        """Build an env action from a skill name and native parameters (box centre if None)."""
        i = self.index(name)
        s = self.skills[i]
        if native is None:
            native = [(lo + hi) / 2 for lo, hi in zip(s.low, s.high, strict=True)]
        return {"skill": i, "params": self.from_native(i, native)}

    # ------------------------------------------------------------ validation
    def validate(self, action: Any) -> tuple[int, np.ndarray]:
        """Check an action and return ``(skill index, normalised params)``.

        Raises :class:`InvalidActionError` with a one-line message naming what is wrong and
        what is allowed.
        """
        if not isinstance(action, Mapping) or set(action) != {"skill", "params"}:
            raise InvalidActionError(
                "an action is a dict {'skill': int, 'params': array of shape "
                f"({self.max_params},) in [-1, 1]}}, got {type(action).__name__}"
                + (f" with keys {sorted(action)}" if isinstance(action, Mapping) else "")
            )
        skill = action["skill"]
        if isinstance(skill, np.ndarray) and skill.shape == ():
            skill = skill.item()
        if isinstance(skill, bool) or not isinstance(skill, int | np.integer):
            raise InvalidActionError(f"action['skill'] must be an int, got {skill!r}")
        if not 0 <= int(skill) < self.num_skills:
            raise InvalidActionError(
                f"skill index {int(skill)} out of range; allowed 0..{self.num_skills - 1} "
                f"({', '.join(self.names)})"
            )
        raw = action["params"]
        kind = np.asarray(raw).dtype.kind if not isinstance(raw, str) else "U"
        if kind not in "iuf":
            raise InvalidActionError(
                f"action['params'] must be real numbers (ints or floats), got {raw!r}")
        params = np.asarray(raw, dtype=np.float64)
        if params.shape != (self.max_params,):
            raise InvalidActionError(
                f"action['params'] must have shape ({self.max_params},), got {params.shape}"
            )
        if not np.all(np.isfinite(params)):
            raise InvalidActionError("action['params'] contains NaN or infinite values")
        if np.any(np.abs(params) > 1.0 + 1e-6):
            raise InvalidActionError(
                f"action['params'] must lie in [-1, 1] (normalised), got {params.tolist()}"
            )
        return int(skill), np.clip(params, -1.0, 1.0).astype(np.float32)

    def describe(self) -> dict[str, Any]:
        """A JSON-friendly description (saved beside checkpoints)."""
        return {
            "tasks": list(self.tasks),
            "skills": [
                {
                    "name": s.name,
                    "type": s.skill_type,
                    "object": s.obj,
                    "low": list(s.low),
                    "high": list(s.high),
                    "param_names": list(s.param_names),
                    "goal_for": list(s.goal_for),
                }
                for s in self.skills
            ],
        }

    @classmethod
    def from_description(cls, d: Mapping[str, Any]) -> SkillLibrary:
        skills = tuple(
            SkillSpec(
                skill_type=s["type"],
                obj=s["object"],
                low=tuple(s["low"]),
                high=tuple(s["high"]),
                param_names=tuple(s["param_names"]),
                goal_for=tuple(s["goal_for"]),
            )
            for s in d["skills"]
        )
        return cls(skills=skills, tasks=tuple(d["tasks"]))
