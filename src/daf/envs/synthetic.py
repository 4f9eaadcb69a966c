"""LockChain: a tiny physics-free skill env for testing the learner end to end.

A chain of K locks must be opened in order. Skill ``open(lock_k)`` takes one parameter (a
key angle in ``[0, 1]``) and is afforded only when lock k is closed, lock k-1 is open (or
k = 0) and the angle falls in a window of width ``window`` (30% of the box by default).
Each lock has its own window centre ``c_k = clip(base_k + 0.3 s, 0.15, 0.85)``, where
``s`` in ``[-1, 1]`` is drawn per episode and shown in the observation, so a learner that
ignores the state cannot find the windows. Two distractor skills change nothing:
``wiggle(handle)`` (always afforded, one parameter) and ``knock(door)`` (two parameters,
afforded only in one corner of its box). The goal skill ``all_open(chain)`` is afforded
exactly when every lock is open.

Observation ``"state"``: ``[open_0, ..., open_{K-1}, s, d]`` where ``d`` is an irrelevant
per-episode distractor value. The ground-truth skeleton of task ``"chain"`` is
``open(lock_0), ..., open(lock_{K-1}), all_open(chain)`` (K + 1 steps); the default step
budget T is 3K. A step costs microseconds.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from daf.envs.base import SkillEnv
from daf.skills.library import InvalidActionError, SkillLibrary, SkillSpec

DEFAULT_LOCKS = 4
MAX_LOCKS = 16
#: the one task of the env; its goal skill is ``all_open(chain)``.
TASK = "chain"


def _window_bases(num_locks: int) -> np.ndarray:
    """Fixed per-lock window centres before the per-episode shift, spread over [0.35, 0.65]."""
    golden = 0.6180339887498949
    return 0.35 + 0.3 * ((np.arange(num_locks) * golden) % 1.0)


def _build(num_locks: int) -> SkillLibrary:
    skills = [
        SkillSpec("open", f"lock_{k}", (0.0,), (1.0,), ("angle",)) for k in range(num_locks)
    ]
    skills.append(SkillSpec("wiggle", "handle", (0.0,), (1.0,), ("amplitude",)))
    skills.append(SkillSpec("knock", "door", (0.0, 0.0), (1.0, 1.0), ("x", "y")))
    skills.append(SkillSpec("all_open", "chain", goal_for=(TASK,)))
    return SkillLibrary(skills=tuple(skills), tasks=(TASK,))


class LockChainEnv(SkillEnv):
    """A chain of ``num_locks`` locks opened in order by parameterised ``open`` skills."""

    def __init__(
        self,
        task: str = TASK,
        num_locks: int = DEFAULT_LOCKS,
        window: float = 0.3,
        obs: str = "state",
        step_budget: int | None = None,
        image_size: int = 64,
        render_mode: str | None = "rgb_array",
    ) -> None:
        if isinstance(num_locks, bool) or not isinstance(num_locks, int):
            raise InvalidActionError(f"num_locks must be an int, got {num_locks!r}")
        if not 1 <= num_locks <= MAX_LOCKS:
            raise InvalidActionError(f"num_locks must be in 1..{MAX_LOCKS}, got {num_locks}")
        if not 0.0 < window <= 1.0:
            raise InvalidActionError(f"window must be in (0, 1], got {window}")
        self.num_locks = num_locks
        self.window = float(window)
        self._bases = _window_bases(num_locks)
        super().__init__(
            task=task,
            obs=obs,
            step_budget=3 * num_locks if step_budget is None else step_budget,
            image_size=image_size,
            render_mode=render_mode,
        )
        self._open = np.zeros(num_locks, dtype=bool)
        self._shift = 0.0
        self._distractor = 0.0
        self._centres = self._bases.copy()

    # The library depends on num_locks, so it is built per instance (the base calls this
    # hook from __init__, after num_locks is set).
    def _build_library(self) -> SkillLibrary:
        return _build(self.num_locks)

    @property
    def skeletons(self) -> Mapping[str, tuple[str, ...]]:
        """Ground-truth skill skeleton per task (for validation and oracle baselines only)."""
        opens = tuple(f"open(lock_{k})" for k in range(self.num_locks))
        return {TASK: (*opens, "all_open(chain)")}

    def window_centres(self) -> np.ndarray:
        """Native window centres of the current episode, ``(K,)`` (for tests and oracles)."""
        return self._centres.copy()

    def open_action(self, k: int | None = None) -> dict[str, object]:
        """The action that opens lock ``k`` (default: the first closed one, or the last lock
        if all are open) at its window centre; privileged, for tests and oracles."""
        if k is None:
            closed = np.flatnonzero(~self._open)
            k = int(closed[0]) if closed.size else self.num_locks - 1
        return self.library.action(f"open(lock_{k})", [self._centres[k]])

    def exploration_cell(self) -> tuple[int, ...]:
        """How many locks are open."""
        return (int(self._open.sum()),)

    # ------------------------------------------------------------------ hooks
    def _state_dim(self) -> int:
        return self.num_locks + 2

    def _state(self) -> np.ndarray:
        return np.concatenate(
            [self._open.astype(np.float32), [self._shift, self._distractor]]
        ).astype(np.float32)

    def _reset_world(self, rng: np.random.Generator, task: str) -> None:
        self._open = np.zeros(self.num_locks, dtype=bool)
        self._shift = float(rng.uniform(-1.0, 1.0))
        self._distractor = float(rng.uniform(-1.0, 1.0))
        self._centres = np.clip(self._bases + 0.3 * self._shift, 0.15, 0.85)

    def _feasible(self, skill: int, native: np.ndarray) -> bool:
        k = self.num_locks
        if skill < k:
            ready = not self._open[skill] and (skill == 0 or bool(self._open[skill - 1]))
            return ready and abs(float(native[0]) - self._centres[skill]) <= self.window / 2
        if skill == k:  # wiggle(handle)
            return True
        if skill == k + 1:  # knock(door)
            return bool(native[0] > 0.7 and native[1] > 0.7)
        return bool(self._open.all())  # all_open(chain)

    def _execute(self, skill: int, native: np.ndarray) -> None:
        if skill < self.num_locks:
            self._open[skill] = True

    def _render_rgb(self, width: int, height: int) -> np.ndarray:
        img = np.full((height, width, 3), 40, dtype=np.uint8)
        cell = max(1, width // self.num_locks)
        for i, is_open in enumerate(self._open):
            colour = (60, 200, 60) if is_open else (200, 60, 60)
            img[height // 3 : 2 * height // 3, i * cell + 1 : (i + 1) * cell - 1] = colour
        return img
