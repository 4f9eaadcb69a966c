"""A fixed camera and RGB rendering with PyBullet's CPU (tiny) renderer."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p


@dataclass(frozen=True)
class Camera:
    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov: float = 50.0
    near: float = 0.05
    far: float = 5.0


def render(client: int, cam: Camera, width: int, height: int) -> np.ndarray:
    """``(height, width, 3)`` uint8 RGB image from ``cam``."""
    view = p.computeViewMatrix(cam.eye, cam.target, cam.up)
    proj = p.computeProjectionMatrixFOV(cam.fov, width / height, cam.near, cam.far)
    _, _, rgba, _, _ = p.getCameraImage(
        width, height, view, proj, renderer=p.ER_TINY_RENDERER, shadow=0,
        physicsClientId=client,
    )
    img = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)
    return np.ascontiguousarray(img[:, :, :3])
