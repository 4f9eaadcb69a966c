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

import numpy as np

from daf.agents.skeleton_search import SkeletonSearchOracle
from daf.envs.kitchen import MIN_BEANS, KitchenEnv


class KitchenOracle(SkeletonSearchOracle):
    env_type = KitchenEnv
    domain = "kitchen"

    def __init__(self, seed: int = 0, candidates: int = 4, max_trials: int = 40) -> None:
        super().__init__(seed, candidates, max_trials)

    def propose(self, k: int) -> np.ndarray:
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

    def progress(self, k: int) -> bool:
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
