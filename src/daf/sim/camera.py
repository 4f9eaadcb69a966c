"""A fixed camera and RGB rendering with PyBullet's CPU (tiny) renderer."""

from __future__ import annotations

from collections.abc import Sequence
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


def pixels_showing(client: int, cam: Camera, bodies: Sequence[int], width: int = 128,
                   height: int = 128, threshold: int = 30) -> int:
    """How many pixels of a ``(height, width)`` frame from ``cam`` show ``bodies``: those whose
    RGB changes by more than ``threshold`` (summed over the channels) when the bodies are
    made invisible. Their colours are restored afterwards; nothing moves, so the simulation
    is as it was."""
    if not bodies:
        return 0
    colours = {b: p.getVisualShapeData(b, physicsClientId=client)[0][7] for b in bodies}
    shown = render(client, cam, width, height).astype(int)
    for b in bodies:
        p.changeVisualShape(b, -1, rgbaColor=[0, 0, 0, 0], physicsClientId=client)
    hidden = render(client, cam, width, height).astype(int)
    for b, colour in colours.items():
        p.changeVisualShape(b, -1, rgbaColor=colour, physicsClientId=client)
    return int((np.abs(shown - hidden).sum(-1) > threshold).sum())
