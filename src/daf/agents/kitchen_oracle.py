"""An oracle for the Kitchen domain that shows each task is solvable in this physics.

Like the Tool-Use oracle it follows the ground-truth skeleton with privileged access (true
poses and bead counts, saving and restoring the simulator). Candidates come from hand-written
proposal boxes around what works (a pull that frees the mug, a top grasp from the drawer and
a side grasp afterwards, centred placements, a pour offset that lands the beans in the
hopper); a depth-first search over the skeleton keeps the first candidates whose simulated
outcome lets the rest of the skeleton reach the goal. The plan found is then executed; if a
real outcome differs from the simulated one, the oracle searches again from there.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from daf.envs.kitchen import MIN_BEANS, KitchenEnv
from daf.skills.kitchen import SKELETONS


class KitchenOracle:
    name = "oracle"

    def __init__(self, seed: int = 0, candidates: int = 4, max_trials: int = 40) -> None:
        self.rng = np.random.default_rng(seed)
        self.candidates = candidates
        self.max_trials = max_trials
        self.env: KitchenEnv | None = None
        self._skeleton: tuple[str, ...] = ()
        self._plan: list[dict[str, Any]] = []
        self._k = 0
        self._trials = 0

    def reset(self, env: Any, obs: dict[str, Any], info: dict[str, Any]) -> None:
        if not isinstance(env, KitchenEnv):
            raise TypeError("KitchenOracle needs the kitchen env (privileged access)")
        self.env = env
        self._skeleton = SKELETONS[info["task"]]
        self._k = 0
        self._plan = []

    def _propose(self, k: int) -> np.ndarray:
        """Native parameters for skeleton step k, from the oracle's proposal boxes."""
        r, name = self.rng, self._skeleton[k]
        if name == "open(drawer)":
            return np.array([r.uniform(-0.01, 0.01), r.uniform(-0.02, 0.02),
                             r.uniform(0.02, 0.04), r.uniform(0.17, 0.24)])
        if name == "grasp(mug)":
            orient = 4.5 if k == 1 else float(r.choice([0.5, 1.5, 2.5]))
            return np.array([r.uniform(0.008, 0.02), orient])
        if name.startswith("place"):
            return r.uniform(-0.008, 0.008, 2)
        if name.startswith("pour"):
            return np.array([r.uniform(-0.01, 0.01), r.uniform(0.03, 0.05),
                             r.uniform(2.3, 2.9)])
        return np.zeros(0)

    def _progress(self, k: int) -> bool:
        """Whether skeleton step k had the effect the skeleton needs."""
        assert self.env is not None
        env, name = self.env, self._skeleton[k]
        if name == "open(drawer)":
            return env.drawer_opening() > 0.15
        if name == "grasp(mug)":
            return env.held == "mug"
        if name == "place(bean_tap)":
            return env.held is None and env.bead_counts()["mug"]["bean"] >= MIN_BEANS
        if name.startswith("place"):
            return env.held is None
        if name.startswith("pour"):
            return env.bead_counts()["coffee_machine"]["bean"] >= MIN_BEANS
        return True

    def _search(self, k: int) -> list[dict[str, Any]] | None:
        assert self.env is not None
        env, lib = self.env, self.env.library
        if k == len(self._skeleton) - 1:
            return [] if env.goal_reached(env.task) else None
        skill = lib.index(self._skeleton[k])
        for _ in range(self.candidates):
            if self._trials >= self.max_trials:
                return None
            action = {"skill": skill, "params": lib.from_native(skill, self._propose(k))}
            if not env.is_feasible(action):
                continue
            self._trials += 1
            snap = env.save_state()
            env.step(action)
            rest = self._search(k + 1) if self._progress(k) else None
            env.restore_state(snap)
            env.discard_state(snap)
            if rest is not None:
                return [action, *rest]
        return None

    def act(self, obs: dict[str, Any], info: dict[str, Any]) -> dict[str, Any]:
        assert self.env is not None
        lib = self.env.library
        if self._k > 0 and not self._progress(self._k - 1):
            self._k -= 1  # the last step did not do what the search saw: redo it
            self._plan = []
        if not self._plan:
            self._trials = 0
            found = self._search(self._k)
            if not found:
                k = min(self._k, len(self._skeleton) - 1)
                skill = lib.index(self._skeleton[k])
                self._k += 1
                return {"skill": skill, "params": lib.from_native(skill, self._propose(k))}
            self._plan = found
        action = self._plan.pop(0)
        self._k += 1
        return action
