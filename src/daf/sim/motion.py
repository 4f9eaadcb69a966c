"""Motion planning in the gripper's pose space q = (x, y, z, yaw) with OMPL's RRT-Connect.

A query first tries two fixed candidates, cheap and deterministic: the straight motion (which
RRT-Connect's connect step would find anyway) and a transit through a safe height (straight
up, across while turning, straight down). Otherwise RRT-Connect searches in SE(2) x R (x, y,
yaw and z) within a budget of validity checks, and every segment of the simplified path is
re-checked by conservative advancement.

OMPL's random generator is reseeded before every RRT-Connect query from :data:`OMPL_SEED` and
the query's own start and goal (:func:`query_seed`), and each query builds its planner, space
and samplers afresh: the path found depends only on the query and the world it is checked
against, not on what the process planned before. An evaluation in a long training process
and one in a fresh ``daf eval`` therefore see the same motions.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou

OMPL_SEED = 20210601
ou.setLogLevel(ou.LOG_ERROR)


def query_seed(q0: np.ndarray, q1: np.ndarray) -> int:
    """A nonzero 32-bit seed determined by :data:`OMPL_SEED` and the query (q0, q1), rounded
    to 1e-6 so that float noise below the planner's resolution does not change it."""
    key = np.round(np.concatenate([q0, q1]).astype(np.float64), 6) + 0.0  # no -0.0
    return zlib.crc32(key.tobytes(), OMPL_SEED) or 1


def _reseed(seed: int) -> None:
    """Restart OMPL's seed sequence (OMPL reports an error when seeds were drawn before;
    restarting is the point here, so the report is silenced for the call)."""
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(seed)
    finally:
        ou.setLogLevel(ou.LOG_ERROR)


@dataclass(frozen=True)
class MotionConfig:
    """Workspace bounds of the gripper and the RRT-Connect budget."""

    low: tuple[float, float, float] = (-0.4, -0.7, 0.0)
    """Lowest gripper x, y, z (x = -0.4 is the virtual wall)."""
    high: tuple[float, float, float] = (1.0, 0.7, 0.4)
    transit_z: float | None = 0.22
    """Height of the fixed transit candidate (None: straight line, then RRT-Connect only)."""
    max_checks: int = 1500
    """State and motion checks RRT-Connect may spend before the query is declared infeasible."""
    resolution: float = 0.01
    """OMPL's state-check resolution (a fraction of the extent); motions are checked exactly
    by the caller's segment check."""
    simplify: bool = True


PoseOk = Callable[[np.ndarray], bool]
SegmentOk = Callable[[np.ndarray, np.ndarray], bool]


class MotionPlanner:
    """Plans collision-free gripper motions; collision semantics come from the callbacks."""

    def __init__(self, cfg: MotionConfig) -> None:
        self.cfg = cfg
        self.rrt_calls = 0

    def in_bounds(self, q: np.ndarray) -> bool:
        lo, hi = self.cfg.low, self.cfg.high
        return all(lo[i] - 1e-9 <= q[i] <= hi[i] + 1e-9 for i in range(3))

    def plan(
        self, q0: np.ndarray, q1: np.ndarray, pose_ok: PoseOk, segment_ok: SegmentOk
    ) -> list[np.ndarray] | None:
        """Waypoints from q0 to q1 (both included), or None if no path was found."""
        if not (self.in_bounds(q0) and self.in_bounds(q1)) or not pose_ok(q1):
            return None
        if segment_ok(q0, q1):
            return [q0.copy(), q1.copy()]
        if self.cfg.transit_z is not None:
            a, b = q0.copy(), q1.copy()
            a[2] = b[2] = max(self.cfg.transit_z, q0[2], q1[2])
            via = [q0.copy(), a, b, q1.copy()]
            if all(pose_ok(v) for v in (a, b)) and all(
                segment_ok(u, v) for u, v in zip(via[:-1], via[1:], strict=True)
            ):
                return via
        if not pose_ok(q0):  # RRT-Connect cannot grow a tree from a start in collision
            return None
        return self._rrt(q0, q1, pose_ok, segment_ok)

    def _rrt(
        self, q0: np.ndarray, q1: np.ndarray, pose_ok: PoseOk, segment_ok: SegmentOk
    ) -> list[np.ndarray] | None:
        _reseed(query_seed(q0, q1))
        self.rrt_calls += 1
        cfg = self.cfg
        se2 = ob.SE2StateSpace()
        b2 = ob.RealVectorBounds(2)
        for i in range(2):
            b2.setLow(i, cfg.low[i])
            b2.setHigh(i, cfg.high[i])
        se2.setBounds(b2)
        rz = ob.RealVectorStateSpace(1)
        bz = ob.RealVectorBounds(1)
        bz.setLow(0, cfg.low[2])
        bz.setHigh(0, cfg.high[2])
        rz.setBounds(bz)
        space = ob.CompoundStateSpace()
        space.addSubspace(se2, 1.0)
        space.addSubspace(rz, 1.0)
        checks = [0]

        def to_q(s: ob.State) -> np.ndarray:
            a, z = s[0], s[1]
            return np.array([a.getX(), a.getY(), z[0], a.getYaw()])

        def valid(s: ob.State) -> bool:
            checks[0] += 1
            return bool(pose_ok(to_q(s)))

        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(cfg.resolution)
        motion = _MotionValidator(si, segment_ok, to_q, checks)
        si.setMotionValidator(motion)
        ss.setPlanner(og.RRTConnect(si))
        start, goal = space.allocState(), space.allocState()
        for st, q in ((start, q0), (goal, q1)):
            st[0].setX(float(q[0]))
            st[0].setY(float(q[1]))
            st[0].setYaw(float(math.remainder(q[3], 2 * math.pi)))
            st[1][0] = float(q[2])
        ss.setStartAndGoalStates(start, goal)
        ptc = ob.PlannerTerminationCondition(lambda: checks[0] >= cfg.max_checks)
        solved = ss.solve(ptc)
        if not (solved and ss.haveExactSolutionPath()):
            return None
        if cfg.simplify:
            ss.simplifySolution()
        path = ss.getSolutionPath()
        waypoints = [to_q(path.getState(i)) for i in range(path.getStateCount())]
        waypoints[0], waypoints[-1] = q0.copy(), q1.copy()
        del ss, motion, si
        return waypoints


class _MotionValidator(ob.MotionValidator):
    """Lets RRT-Connect check motions with the caller's exact segment check."""

    def __init__(self, si: ob.SpaceInformation, segment_ok: SegmentOk,
                 to_q: Callable[[ob.State], np.ndarray], checks: list[int]) -> None:
        super().__init__(si)
        self._segment_ok = segment_ok
        self._to_q = to_q
        self._checks = checks

    def checkMotion(self, s1: ob.State, s2: ob.State, *last_valid: object) -> bool:  # noqa: N802
        self._checks[0] += 1
        return bool(self._segment_ok(self._to_q(s1), self._to_q(s2)))
