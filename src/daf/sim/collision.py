"""Collision queries in a PyBullet client of their own, so a query never touches the live world.

:class:`CollisionWorld` mirrors the scene's geometry. Before a query the caller syncs the poses
of the movable bodies; the gripper (and the object it holds, rigidly attached) is then placed at
candidate poses q = (x, y, z, yaw) and its clearance to everything else measured with
``getClosestPoints``. Segments between poses are checked by conservative advancement: a step
never moves any point of the gripper or held object further than the clearance just measured,
so no obstacle, however thin, is jumped over.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from itertools import product

import numpy as np
import pybullet as p

from daf.sim.bodies import BodySpec, build_body
from daf.sim.transforms import Transform, compose, interpolate, pose_distance, pose_to_transform

_FAR: Transform = ((0.0, 0.0, -50.0), (0.0, 0.0, 0.0, 1.0))
_CAP = 0.1  # clearances beyond this are reported as this


def spec_radius(spec: BodySpec, tf: Transform) -> float:
    """Largest distance from the origin of any box corner of ``spec`` placed at ``tf``."""
    best = 0.0
    for part in spec.parts:
        for signs in product((-1.0, 1.0), repeat=3):
            corner = tuple(o + s * h for o, s, h in zip(part.offset, signs, part.half, strict=True))
            pos, _ = compose(tf, (corner, (0.0, 0.0, 0.0, 1.0)))  # type: ignore[arg-type]
            best = max(best, float(np.linalg.norm(pos)))
    return best


class CollisionWorld:
    """Query-only copy of a scene: body names -> geometry, plus the gripper."""

    def __init__(self, bodies: Mapping[str, BodySpec], gripper: BodySpec, margin: float) -> None:
        self.client = p.connect(p.DIRECT)
        self.margin = margin
        self.specs = dict(bodies)
        self.ids = {name: build_body(self.client, spec, *_FAR) for name, spec in bodies.items()}
        self.gripper_spec = gripper
        self.gripper = build_body(self.client, gripper, *_FAR)
        self.gripper_radius = spec_radius(gripper, ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)))
        self.checks = 0

    def close(self) -> None:
        if self.client >= 0:
            p.disconnect(physicsClientId=self.client)
            self.client = -1

    # ------------------------------------------------------------------ setup
    def sync(self, poses: Mapping[str, Transform]) -> None:
        """Set the poses of named bodies (the movable objects) to match the live world."""
        for name, (pos, orn) in poses.items():
            p.resetBasePositionAndOrientation(self.ids[name], pos, orn, physicsClientId=self.client)

    def reach(self, held: str | None, held_tf: Transform | None) -> float:
        """Radius around the gripper origin that the gripper and its held object occupy."""
        if held is None or held_tf is None:
            return self.gripper_radius
        return max(self.gripper_radius, spec_radius(self.specs[held], held_tf))

    def add_sensor(self, spec: BodySpec) -> int:
        """A body that is never an obstacle, used to ask what overlaps a region."""
        return build_body(self.client, spec, *_FAR)

    def overlapping(self, sensor: int, q: np.ndarray, names: Iterable[str],
                    depth: float = 0.0) -> str | None:
        """The named body that overlaps ``sensor`` placed at gripper pose q most deeply (by
        at least ``depth``; 0: touching counts)."""
        tf = pose_to_transform(q)
        p.resetBasePositionAndOrientation(sensor, tf[0], tf[1], physicsClientId=self.client)
        best, best_d = None, 0.0
        for name in names:
            pts = p.getClosestPoints(sensor, self.ids[name], 0.0, physicsClientId=self.client)
            for pt in pts:
                if pt[8] > -depth:
                    continue
                if pt[8] < best_d or best is None:
                    best, best_d = name, pt[8]
        p.resetBasePositionAndOrientation(sensor, *_FAR, physicsClientId=self.client)
        return best

    # ---------------------------------------------------------------- queries
    def clearance(
        self,
        q: np.ndarray,
        held: str | None = None,
        held_tf: Transform | None = None,
        ignore: Iterable[str] = (),
        cap: float = _CAP,
    ) -> float:
        """Smallest distance between {gripper, held object} at pose q and every other body.

        Distances above ``cap`` are reported as ``cap`` (a smaller cap is a faster query).
        """
        return self.transform_clearance(pose_to_transform(q), held, held_tf, ignore, cap)

    def transform_clearance(
        self,
        tf: Transform,
        held: str | None = None,
        held_tf: Transform | None = None,
        ignore: Iterable[str] = (),
        cap: float = _CAP,
        stop_at: float | None = None,
    ) -> float:
        """:meth:`clearance` for the gripper at an arbitrary transform ``tf`` (any wrist
        orientation). With ``stop_at``, returns as soon as a distance <= ``stop_at`` is seen
        (enough to know a margin is violated)."""
        self.checks += 1
        c = self.client
        p.resetBasePositionAndOrientation(self.gripper, tf[0], tf[1], physicsClientId=c)
        moving = [self.gripper]
        if held is not None and held_tf is not None:
            pos, orn = compose(tf, held_tf)
            p.resetBasePositionAndOrientation(self.ids[held], pos, orn, physicsClientId=c)
            moving.append(self.ids[held])
        skip = set(ignore) | ({held} if held else set())
        best = cap
        for name, body in self.ids.items():
            if name in skip:
                continue
            for m in moving:
                pts = p.getClosestPoints(m, body, cap, physicsClientId=c)
                if pts:
                    best = min(best, min(pt[8] for pt in pts))
                    if stop_at is not None and best <= stop_at:
                        return best
        return best

    def pose_free(self, q: np.ndarray, held: str | None = None,
                  held_tf: Transform | None = None, ignore: Iterable[str] = ()) -> bool:
        return self.clearance(q, held, held_tf, ignore, cap=2 * self.margin) > self.margin

    def segment_free(
        self,
        q0: np.ndarray,
        q1: np.ndarray,
        held: str | None = None,
        held_tf: Transform | None = None,
        ignore: Iterable[str] = (),
    ) -> bool:
        """Whether the straight motion q0 -> q1 is collision-free (endpoints included)."""
        ignore = tuple(ignore)
        if not self.pose_free(q1, held, held_tf, ignore):
            return False
        length = pose_distance(q0, q1, self.reach(held, held_tf))
        if length < 1e-9:
            return True
        s = 0.0
        while s < 1.0:
            d = self.clearance(interpolate(q0, q1, s), held, held_tf, ignore)
            if d <= 0.0 or (s == 0.0 and d <= self.margin):
                return False
            s += max(0.9 * d / length, 1e-4)
        return True
