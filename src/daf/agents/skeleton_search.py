"""The search shared by the privileged oracles: depth-first over a ground-truth skeleton.

An oracle proposes native parameters for each skeleton step (:meth:`propose`, its own
knowledge of what tends to work) and says whether a step had the effect the skeleton needs
(:meth:`progress`). The search tries up to ``candidates`` feasible proposals per step in
simulation (saving and restoring the env), keeps the first whose outcome lets the rest of the
skeleton reach the goal, and the oracle then executes that plan; when a real outcome differs
from the simulated one, it searches again from there.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np


class SkeletonSearchOracle(ABC):
    """Base of the oracles; subclasses set ``env_type`` and implement the two hooks."""

    name = "oracle"
    env_type: type = object
    domain = ""

    def __init__(self, seed: int = 0, candidates: int = 6, max_trials: int = 80) -> None:
        self.rng = np.random.default_rng(seed)
        self.candidates = candidates
        self.max_trials = max_trials
        self.env: Any = None
        self._skeleton: tuple[str, ...] = ()
        self._task = ""
        self._plan: list[dict[str, Any]] = []
        self._k = 0
        self._trials = 0

    def reset(self, env: Any, obs: dict[str, Any], info: dict[str, Any],
              task: str | None = None) -> None:
        """Start following the skeleton of ``task`` (default: the episode's own task; another
        task's skeleton plays that task inside the episode, e.g. red within stack)."""
        if not isinstance(env, self.env_type):
            raise TypeError(f"{type(self).__name__} needs the {self.domain} env "
                            "(privileged access)")
        self.env = env
        self._task = task or info["task"]
        self._skeleton = self.env.skeletons[self._task]
        self._k = 0
        self._plan = []

    def play(self, env: Any, obs: dict[str, Any], info: dict[str, Any], task: str,
             max_steps: int) -> tuple[dict[str, Any], dict[str, Any], bool]:
        """Play ``task``'s skeleton inside the current episode (e.g. red within stack) until
        its goal holds, the episode ends or ``max_steps`` steps are taken; returns the last
        observation, info and whether the goal holds."""
        self.reset(env, obs, info, task=task)
        for _ in range(max_steps):
            if env.goal_reached(task):
                break
            obs, _, terminated, truncated, info = env.step(self.act(obs, info))
            if terminated or truncated:
                break
        return obs, info, bool(env.goal_reached(task))

    @abstractmethod
    def propose(self, k: int) -> np.ndarray:
        """Native parameters for skeleton step ``k`` at the current state."""

    @abstractmethod
    def progress(self, k: int) -> bool:
        """Whether skeleton step ``k`` just had the effect the skeleton needs."""

    def _search(self, k: int) -> list[dict[str, Any]] | None:
        env, lib = self.env, self.env.library
        if k >= len(self._skeleton) - 1:  # the goal step, or beyond it after best-effort steps
            return [] if env.goal_reached(self._task) else None
        skill = lib.index(self._skeleton[k])
        for _ in range(self.candidates):
            if self._trials >= self.max_trials:
                return None
            action = {"skill": skill, "params": lib.from_native(skill, self.propose(k))}
            if not env.is_feasible(action):
                continue
            self._trials += 1
            snap = env.save_state()
            env.step(action)
            rest = self._search(k + 1) if self.progress(k) else None
            env.restore_state(snap)
            env.discard_state(snap)
            if rest is not None:
                return [action, *rest]
        return None

    def act(self, obs: dict[str, Any], info: dict[str, Any]) -> dict[str, Any]:
        lib = self.env.library
        if self._k > 0 and not self.progress(self._k - 1):
            self._k -= 1  # the last step did not do what the search saw: redo it
            self._plan = []
        if not self._plan:
            self._trials = 0
            found = self._search(self._k)
            if not found:  # nothing found within the budget: a best-effort proposal
                k = min(self._k, len(self._skeleton) - 1)
                skill = lib.index(self._skeleton[k])
                self._k = k + 1  # never past the skeleton's end
                return {"skill": skill, "params": lib.from_native(skill, self.propose(k))}
            self._plan = found
        action = self._plan.pop(0)
        self._k += 1
        return action
