"""Rigid transforms as (position, quaternion xyzw) tuples, and the gripper pose q = (x, y, z, yaw).

The free-floating gripper always points down; its pose is four numbers: position and yaw.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Transform = tuple[Vec3, Quat]

IDENTITY: Transform = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))


def yaw_quat(yaw: float) -> Quat:
    h = 0.5 * yaw
    return (0.0, 0.0, math.sin(h), math.cos(h))


def quat_yaw(q: Quat) -> float:
    """Yaw (rotation about world z) of a quaternion xyzw."""
    x, y, z, w = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def wrap_angle(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def compose(a: Transform, b: Transform) -> Transform:
    pos, orn = p.multiplyTransforms(a[0], a[1], b[0], b[1])
    return (tuple(pos), tuple(orn))  # type: ignore[return-value]


def invert(a: Transform) -> Transform:
    pos, orn = p.invertTransform(a[0], a[1])
    return (tuple(pos), tuple(orn))  # type: ignore[return-value]


def pose_to_transform(q: np.ndarray) -> Transform:
    """Gripper pose q = (x, y, z, yaw) to a transform."""
    return ((float(q[0]), float(q[1]), float(q[2])), yaw_quat(float(q[3])))


def transform_to_pose(t: Transform) -> np.ndarray:
    return np.array([t[0][0], t[0][1], t[0][2], quat_yaw(t[1])])


def pose_distance(a: np.ndarray, b: np.ndarray, radius: float) -> float:
    """Largest displacement of a point within ``radius`` of the gripper between poses a and b."""
    dyaw = abs(wrap_angle(float(b[3] - a[3])))
    return float(np.linalg.norm(b[:3] - a[:3])) + radius * dyaw


def interpolate(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """Pose between a (s=0) and b (s=1), yaw along the shorter arc."""
    out = a + s * (b - a)
    out[3] = wrap_angle(float(a[3] + s * wrap_angle(float(b[3] - a[3]))))
    return out
