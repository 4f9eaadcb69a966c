"""An oracle for the Tool-Use domain that shows each task is solvable in this physics.

It follows the ground-truth skeleton and uses privileged access: the true object poses, and
saving and restoring the simulator to try candidate parameters. Candidates come from
hand-written proposal boxes around what works (a grasp on the correct half of the tool for
hook or poke, a stroke long enough to clear the wall or the pipe); a depth-first search over
the skeleton keeps the first candidates whose simulated outcome lets the rest of the skeleton
reach the goal. The plan found is then executed; if the real outcome of a step differs from
the simulated one, the oracle searches again from there.
"""

from __future__ import annotations

import numpy as np

from daf.agents.skeleton_search import SkeletonSearchOracle
from daf.envs.tool_use import ToolUseEnv


class ToolUseOracle(SkeletonSearchOracle):
    """Proposal boxes and progress checks for red, blue and stack (the search is shared)."""

    env_type = ToolUseEnv
    domain = "tool-use"

    def propose(self, k: int) -> np.ndarray:
        """Native parameters for skeleton step k, from the oracle's proposal boxes."""
        assert self.env is not None
        env, r = self.env, self.rng
        name = self._skeleton[k]
        poses = env.poses()
        if name == "grasp(tool)":
            stroke = next(s for s in self._skeleton[k + 1:] if s.startswith(("hook", "poke")))
            gx = r.uniform(0.02, 0.2) if stroke.startswith("hook") else r.uniform(-0.23, -0.18)
            return np.array([gx, r.uniform(-0.01, 0.01), r.uniform(0.04, 0.05)])
        if name.startswith("grasp"):
            return np.array([r.uniform(-0.03, 0.03), r.uniform(-0.008, 0.008),
                             r.uniform(0.035, 0.05)])
        if name.startswith("place"):  # no parameters with the centred placement
            return r.uniform(-0.01, 0.01, env.library.skills[env.library.index(name)].dim)
        if name.startswith("hook"):
            cx = poses[name[5:-1]][0][0]
            sx = r.uniform(-0.07, -0.045)
            dx = np.clip(-0.25 - cx + (-sx - 0.0375) + r.uniform(-0.03, 0.03), 0.2, 0.4)
            return np.array([sx, r.uniform(-0.04, 0.04), dx, r.uniform(-0.1, 0.0)])
        if name.startswith("poke"):
            cx = poses[name[5:-1]][0][0]
            sx = r.uniform(0.05, 0.08)
            dx = np.clip(r.uniform(-0.06, 0.0) - cx - sx, -0.4, -0.1)
            return np.array([sx, r.uniform(-0.01, 0.01), r.uniform(0.0, 0.008), dx])
        return np.zeros(0)

    def progress(self, k: int) -> bool:
        """Whether skeleton step k had the effect the skeleton needs."""
        assert self.env is not None
        env, name = self.env, self._skeleton[k]
        poses = env.poses()
        if name.startswith("grasp"):
            return env.held == name[6:-1]
        if name == "hook(cube1)":
            return poses["cube1"][0][0] > -0.37
        if name == "poke(cube2)":
            return poses["cube2"][0][0] < 0.06
        if name.startswith("place"):
            return env.held is None
        return True

    # ---------------------------------------------------------------- search
