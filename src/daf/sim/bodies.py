"""Bodies built from PyBullet box primitives; the physics client is always passed in."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import pybullet as p

from daf.sim.transforms import Quat, Vec3


@dataclass(frozen=True)
class BoxPart:
    """One box of a compound body: half extents and offset in the body frame."""

    half: Vec3
    offset: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class BodySpec:
    """A rigid body made of boxes."""

    name: str
    parts: tuple[BoxPart, ...]
    mass: float = 0.0
    rgba: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)
    friction: float = 0.5
    collide: bool = True


def box_shapes(client: int, spec: BodySpec) -> tuple[int, int]:
    """The collision and visual shape ids of ``spec``'s boxes (collision -1 when it does
    not collide), for ``createMultiBody``'s base or links."""
    halves = [list(part.half) for part in spec.parts]
    offsets = [list(part.offset) for part in spec.parts]
    n = len(spec.parts)
    col = -1
    if spec.collide:
        col = p.createCollisionShapeArray(
            [p.GEOM_BOX] * n, halfExtents=halves, collisionFramePositions=offsets,
            physicsClientId=client,
        )
    vis = p.createVisualShapeArray(
        [p.GEOM_BOX] * n, halfExtents=halves, visualFramePositions=offsets,
        rgbaColors=[list(spec.rgba)] * n, physicsClientId=client,
    )
    return int(col), int(vis)


def build_body(
    client: int, spec: BodySpec, pos: Vec3, orn: Quat = (0.0, 0.0, 0.0, 1.0)
) -> int:
    """Create ``spec`` in ``client`` at the given pose and return its body id."""
    col, vis = box_shapes(client, spec)
    body = p.createMultiBody(spec.mass, col, vis, pos, orn, physicsClientId=client)
    if spec.collide:
        p.changeDynamics(body, -1, lateralFriction=spec.friction, physicsClientId=client)
    return int(body)


def box(name: str, half: Sequence[float], **kwargs: object) -> BodySpec:
    """A single-box body."""
    h = (float(half[0]), float(half[1]), float(half[2]))
    return BodySpec(name=name, parts=(BoxPart(h),), **kwargs)  # type: ignore[arg-type]
