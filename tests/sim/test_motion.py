"""The motion planner finds paths around obstacles (with RRT-Connect when it must)."""

from __future__ import annotations

import numpy as np

from daf.sim.motion import MotionConfig, MotionPlanner
from daf.sim.transforms import interpolate


def wall_world(gap_low: float, gap_high: float):
    """A wall at x = 0 spanning everything but a window of y in (gap_low, gap_high) and
    z < 0.1: neither the straight line nor a transit above it gets through."""

    def pose_ok(q: np.ndarray) -> bool:
        return not (abs(q[0]) < 0.05 and not (gap_low < q[1] < gap_high and q[2] < 0.1))

    def segment_ok(a: np.ndarray, b: np.ndarray) -> bool:
        return all(pose_ok(interpolate(a, b, s)) for s in np.linspace(0, 1, 60))

    return pose_ok, segment_ok


def test_straight_path_when_free() -> None:
    planner = MotionPlanner(MotionConfig())
    q0, q1 = np.array([0.2, 0.0, 0.1, 0.0]), np.array([0.6, 0.3, 0.2, 1.0])
    path = planner.plan(q0, q1, lambda q: True, lambda a, b: True)
    assert path is not None and len(path) == 2 and planner.rrt_calls == 0


def test_rrt_connect_finds_the_window() -> None:
    planner = MotionPlanner(MotionConfig())
    pose_ok, segment_ok = wall_world(0.3, 0.45)
    q0, q1 = np.array([-0.3, -0.4, 0.05, 0.0]), np.array([0.5, -0.4, 0.05, 0.5])
    path = planner.plan(q0, q1, pose_ok, segment_ok)
    assert planner.rrt_calls == 1
    assert path is not None
    assert np.allclose(path[0], q0) and np.allclose(path[-1], q1)
    assert all(segment_ok(a, b) for a, b in zip(path[:-1], path[1:], strict=True))
    crossing = [q for q in path if abs(q[0]) < 0.05]
    assert all(0.3 < q[1] < 0.45 for q in crossing)


def test_no_path_through_a_closed_wall() -> None:
    planner = MotionPlanner(MotionConfig(max_checks=300))
    pose_ok, segment_ok = wall_world(1.0, 1.0)  # no window at all
    q0, q1 = np.array([-0.3, 0.0, 0.05, 0.0]), np.array([0.5, 0.0, 0.05, 0.0])
    assert planner.plan(q0, q1, pose_ok, segment_ok) is None


def test_goal_outside_the_workspace_is_rejected() -> None:
    planner = MotionPlanner(MotionConfig())
    q0, q1 = np.array([0.0, 0.0, 0.1, 0.0]), np.array([-0.45, 0.0, 0.1, 0.0])
    assert planner.plan(q0, q1, lambda q: True, lambda a, b: True) is None


def test_an_rrt_path_depends_only_on_its_query() -> None:
    """The same query gives the same path whatever the process planned before it; another
    query draws other samples (OMPL is reseeded per query, not once per process)."""
    pose_ok, segment_ok = wall_world(0.3, 0.45)
    q0, q1 = np.array([-0.3, -0.4, 0.05, 0.0]), np.array([0.5, -0.4, 0.05, 0.5])
    first = MotionPlanner(MotionConfig(simplify=False)).plan(q0, q1, pose_ok, segment_ok)
    other = MotionPlanner(MotionConfig(simplify=False))
    detour = other.plan(q0 + [0.0, 0.05, 0.0, 0.0], q1, pose_ok, segment_ok)
    for _ in range(3):
        other.plan(q1, q0, pose_ok, segment_ok)
    again = other.plan(q0, q1, pose_ok, segment_ok)
    assert first is not None and again is not None and detour is not None
    assert np.array_equal(np.array(first), np.array(again))
    assert len(detour) != len(first) or not np.allclose(np.array(detour)[1:-1],
                                                        np.array(first)[1:-1])
