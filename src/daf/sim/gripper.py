"""The free-floating gripper both domains execute skills with.

A rigid gripper body is driven toward commanded poses by a fixed constraint to the world,
with gravity compensation of itself and what it holds (as an arm's controller would give), so
contacts with the world stay physical: a held tool drags and pushes by contact, nothing is
teleported. Holding is a second fixed constraint to the held body (or one of its links),
with collisions between gripper and held body switched off while held.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pybullet as p

from daf.sim.transforms import Quat, Transform, Vec3


class DrivenGripper:
    """Drive, step, hold and release; the env decides what the motions mean."""

    def __init__(self, client: int, body: int, mass: float, pose: Transform, dt: float,
                 drive_force: float = 400.0, hold_force: float = 2000.0) -> None:
        self.client = client
        self.body = body
        self.mass = mass
        self.dt = dt
        self.drive_force = drive_force
        self.hold_force = hold_force
        self.drive = p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, (0, 0, 0), (0, 0, 0),
                                        pose[0], childFrameOrientation=pose[1],
                                        physicsClientId=client)
        self.grasp_cid: int | None = None
        self.held_body: tuple[int, int] | None = None
        self.held_mass = 0.0
        self.steps = 0
        self.on_step: Callable[[int], None] | None = None
        """Called with the step count after every physics step (e.g. to record frames)."""

    def pose(self) -> Transform:
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        return (tuple(pos), tuple(orn))  # type: ignore[return-value]

    def drive_to(self, pos: Sequence[float], orn: Quat) -> None:
        p.changeConstraint(self.drive, tuple(pos), jointChildFrameOrientation=orn,
                           maxForce=self.drive_force, physicsClientId=self.client)

    def reset_to(self, pos: Vec3, orn: Quat) -> None:
        """Put the gripper at a pose at rest (resets only, between episodes)."""
        p.resetBasePositionAndOrientation(self.body, pos, orn, physicsClientId=self.client)
        p.resetBaseVelocity(self.body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)
        self.drive_to(pos, orn)

    def step(self, n: int) -> None:
        """``n`` physics steps with gravity compensation of the gripper and its load."""
        lift = (0.0, 0.0, 9.81 * (self.mass + self.held_mass))
        for _ in range(n):
            p.applyExternalForce(self.body, -1, lift, (0, 0, 0), p.LINK_FRAME,
                                 physicsClientId=self.client)
            p.stepSimulation(physicsClientId=self.client)
            self.steps += 1
            if self.on_step is not None:
                self.on_step(self.steps)

    def follow(self, waypoints: Sequence[np.ndarray], speed: float, radius: float,
               drive: Callable[[np.ndarray], None], settle: int = 8) -> None:
        """Track the path through poses q = (x, y, z, yaw) at ``speed`` (m/s at ``radius``
        from the gripper), commanding each interpolated pose with ``drive``."""
        for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
            turn = float(np.remainder(b[3] - a[3] + np.pi, 2 * np.pi) - np.pi)
            length = float(np.linalg.norm(b[:3] - a[:3])) + radius * abs(turn)
            n = max(1, int(np.ceil(length / (speed * self.dt))))
            for i in range(1, n + 1):
                s = i / n
                q = a + s * (b - a)
                q[3] = a[3] + s * turn
                drive(q)
                self.step(1)
        self.step(settle)

    def attach(self, body: int, link: int, rel: Transform, mass: float) -> None:
        """Hold ``body`` (``link``; -1 for its base) at ``rel`` in the gripper's frame."""
        c = self.client
        self.grasp_cid = p.createConstraint(
            self.body, -1, body, link, p.JOINT_FIXED, (0, 0, 0), rel[0], (0, 0, 0),
            parentFrameOrientation=rel[1], physicsClientId=c)
        p.changeConstraint(self.grasp_cid, maxForce=self.hold_force, physicsClientId=c)
        p.setCollisionFilterPair(self.body, body, -1, link, 0, physicsClientId=c)
        self.held_body, self.held_mass = (body, link), mass

    def release(self) -> None:
        if self.grasp_cid is not None:
            p.removeConstraint(self.grasp_cid, physicsClientId=self.client)
        if self.held_body is not None:
            body, link = self.held_body
            p.setCollisionFilterPair(self.body, body, -1, link, 1, physicsClientId=self.client)
        self.grasp_cid, self.held_body, self.held_mass = None, None, 0.0
