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

from typing import Any

import numpy as np

from daf.envs.tool_use import ToolUseEnv
from daf.skills.tool_use import SKELETONS


class ToolUseOracle:
    name = "oracle"

    def __init__(self, seed: int = 0, candidates: int = 6, max_trials: int = 80) -> None:
        self.rng = np.random.default_rng(seed)
        self.candidates = candidates
        self.max_trials = max_trials
        self.env: ToolUseEnv | None = None
        self._skeleton: tuple[str, ...] = ()
        self._plan: list[dict[str, Any]] = []
        self._k = 0
        self._trials = 0

    def reset(self, env: Any, obs: dict[str, Any], info: dict[str, Any]) -> None:
        if not isinstance(env, ToolUseEnv):
            raise TypeError("ToolUseOracle needs the tool-use env (privileged access)")
        self.env = env
        self._skeleton = SKELETONS[info["task"]]
        self._k = 0
        self._plan = []

    # ------------------------------------------------------------- proposals
    def _propose(self, k: int) -> np.ndarray:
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
        if name.startswith("place"):
            return r.uniform(-0.01, 0.01, 2)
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

    def _progress(self, k: int) -> bool:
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
    def _search(self, k: int) -> list[dict[str, Any]] | None:
        assert self.env is not None
        env, lib = self.env, self.env.library
        if k == len(self._skeleton) - 1:
            return [] if env.goal_reached(env.task) else None
        skill = lib.index(self._skeleton[k])
        for _ in range(self.candidates):
            if self._trials >= self.max_trials:
                return None
            action = {"skill": skill,
                      "params": lib.from_native(skill, self._propose(k))}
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
            if found is None or not found:
                k = min(self._k, len(self._skeleton) - 1)
                skill = lib.index(self._skeleton[k])
                self._k += 1
                return {"skill": skill, "params": lib.from_native(skill, self._propose(k))}
            self._plan = found
        action = self._plan.pop(0)
        self._k += 1
        return action
