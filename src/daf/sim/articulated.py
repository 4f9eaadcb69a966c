"""Articulated bodies and spheres from primitives (additive to :mod:`daf.sim.bodies`).

:func:`build_prismatic_body` makes a two-part multibody: a static base and one link on a
prismatic joint (a cabinet and its drawer), both compounds of boxes given as
:class:`~daf.sim.bodies.BodySpec`. :func:`build_sphere` makes a small ball (a bead).
"""

from __future__ import annotations

import pybullet as p

from daf.sim.bodies import BodySpec, box_shapes
from daf.sim.transforms import Vec3


def build_prismatic_body(
    client: int, base: BodySpec, link: BodySpec, base_pos: Vec3, link_offset: Vec3,
    axis: Vec3, travel: tuple[float, float], friction_force: float = 2.0,
) -> int:
    """A static ``base`` with ``link`` on a prismatic joint along ``axis`` (base frame).

    The link's frame sits at ``link_offset`` from the base frame when the joint is at 0; the
    joint is limited to ``travel`` and resists motion with ``friction_force`` newtons.
    Returns the body id; the link is link index 0.
    """
    bcol, bvis = box_shapes(client, base)
    lcol, lvis = box_shapes(client, link)
    body = p.createMultiBody(
        baseMass=0.0, baseCollisionShapeIndex=bcol, baseVisualShapeIndex=bvis,
        basePosition=base_pos, baseOrientation=(0, 0, 0, 1),
        linkMasses=[link.mass], linkCollisionShapeIndices=[lcol],
        linkVisualShapeIndices=[lvis], linkPositions=[link_offset],
        linkOrientations=[(0, 0, 0, 1)], linkInertialFramePositions=[(0, 0, 0)],
        linkInertialFrameOrientations=[(0, 0, 0, 1)], linkParentIndices=[0],
        linkJointTypes=[p.JOINT_PRISMATIC], linkJointAxis=[axis], physicsClientId=client,
    )
    p.changeDynamics(body, -1, lateralFriction=base.friction, physicsClientId=client)
    p.changeDynamics(body, 0, lateralFriction=link.friction, jointLowerLimit=travel[0],
                     jointUpperLimit=travel[1], jointLimitForce=500.0,
                     physicsClientId=client)
    p.setJointMotorControl2(body, 0, p.VELOCITY_CONTROL, targetVelocity=0.0,
                            force=friction_force, physicsClientId=client)
    return int(body)


def build_sphere(client: int, radius: float, mass: float, rgba: tuple[float, ...],
                 pos: Vec3, friction: float = 0.3, visual_radius: float | None = None) -> int:
    """A ball of ``radius`` at ``pos``, drawn with ``visual_radius`` (default ``radius``;
    what a camera sees only, the physics is the ``radius`` ball's)."""
    col = p.createCollisionShape(p.GEOM_SPHERE, radius=radius, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_SPHERE, radius=radius if visual_radius is None
                              else visual_radius, rgbaColor=list(rgba),
                              physicsClientId=client)
    body = p.createMultiBody(mass, col, vis, pos, physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=friction, rollingFriction=1e-4,
                     restitution=0.0, physicsClientId=client)
    return int(body)
