"""The Kitchen skills: library, and the motion plan (or infeasibility) of each skill.

The gripper's pose. Motions are planned, as in Tool-Use, in q = (x, y, z, yaw), plus a
discrete *wrist mode*: ``"top"`` (fingers down) or ``"side"`` (the wrist pitched 90 degrees,
fingers pointing horizontally along the gripper's -x, i.e. toward yaw + pi). The collision
world keeps one gripper body per mode, so every planned pose is checked with the right
geometry. The wrist turns between modes only at the transit height (its end poses are
checked, the turn itself in free air is not). Pouring tilts the held mug by rolling the
side-mode wrist about its approach axis: a scripted wrist motion after a planned approach,
checked at four tilt angles on the way.

Parameters theta, in native units (metres, radians), relative to the skill's object:

* ``open(drawer)``: grasp the handle top-down (fingers across the bar) at (dx, dy, dz) from
  the handle's centre, dx, dy in [-0.05, 0.05], dz in [0, 0.06] (palm above the bar's
  centre); then pull by a distance in [0, 0.4] along the drawer's opening direction and let
  go. Pulls past the drawer's remaining travel are infeasible, and so is a grasp whose
  finger gap misses the drawer, or only touches it (the palm too high above the bar, or
  beside it): it would close on nothing and pull nothing.
* ``grasp(mug)``: gap between palm and mug in [0.005, 0.025] and an orientation
  o in [0, 5): floor(o) picks front, left, right, back (side grasps: the gripper on the
  +x, +y, -y, -x side of the mug, 0.015 above its centre) or top (from above). A grasp is
  followed by a lift (top: 0.12 up; side: 0.012 up, then 0.1 back along the approach,
  which slides the mug out from under a tap). Side grasps are impossible in the drawer
  (its walls leave no room for the palm); only a side grasp lets the mug go under a tap
  (the palm of a top grasp hits the nozzle) or pour.
* ``place(surface)``: put the mug down upright with its centre at (dx, dy) in
  [-0.05, 0.05]^2 from the surface's centre; approach from above, or (side grasps only)
  horizontally along the approach axis when above is blocked (under a tap).
* ``pour(coffee_machine)``: with a side grasp, bring the mug's centre to (dx, dy) in
  [-0.1, 0.1]^2 from the hopper's centre, 0.1 above its rim, tilt by an angle in
  [pi/4, pi] about the approach axis, hold, and tilt back (still holding the mug).
* goal skills ``filled_tea(mug)`` (get-tea) and ``filled_coffee(mug)`` (get-coffee): afforded
  exactly when at least 3 tea (coffee) beads lie inside the mug.

A skill is infeasible when its precondition fails (open and grasp need an empty hand, place
and pour a held mug, pour a side grasp; a toppled mug has no defined grasp), when a pose
leaves the workspace, when a target pose is in collision, or when no collision-free motion
is found. Beads are not obstacles for planning.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np
import pybullet as p

from daf.sim.bodies import BodySpec, BoxPart, build_body
from daf.sim.collision import CollisionWorld, spec_radius
from daf.sim.motion import MotionPlanner
from daf.sim.transforms import (
    Quat,
    Transform,
    compose,
    invert,
    pose_to_transform,
    quat_yaw,
    transform_to_pose,
    wrap_angle,
    yaw_quat,
)
from daf.skills import kitchen_scene as S
from daf.skills.library import SkillLibrary, SkillSpec
from daf.skills.motions import Move, Release, Settle

ORIENTATIONS = ("front", "left", "right", "back", "top")
SIDE_YAW = {"front": 0.0, "left": math.pi / 2, "right": -math.pi / 2, "back": math.pi}
"""Yaw of a side-mode gripper (relative to the mug) for each side grasp."""
SIDE_GRASP_DZ = 0.015
LIFT = 0.12
OPEN_BOX = ((-0.05, -0.05, 0.0, 0.0), (0.05, 0.05, 0.06, 0.4))
GRASP_BOX = ((0.005, 0.0), (0.025, 5.0))
PLACE_BOX = ((-0.05, -0.05), (0.05, 0.05))
POUR_BOX = ((-0.1, -0.1, math.pi / 4), (0.1, 0.1, math.pi))
POUR_HEIGHT = 0.1
FILLED = 3
UPRIGHT_COS = math.cos(0.2)
GRIP_DEPTH = 0.001
"""How deep in the finger gap a planned grip must find what it is to hold. The gripper
reaches its commanded pose to within a millimetre (an empty one rests 0.84 mm above it, the
gravity compensation against the drive), so a grip planned on a mere touch (the fingers'
tips on the handle bar's top) closed on nothing."""

TASKS = ("get-tea", "get-coffee")
SKELETONS: dict[str, tuple[str, ...]] = {
    "get-tea": ("open(drawer)", "grasp(mug)", "place(platform)", "grasp(mug)",
                "place(tea_tap)", "filled_tea(mug)"),
    "get-coffee": ("open(drawer)", "grasp(mug)", "place(platform)", "grasp(mug)",
                   "place(bean_tap)", "grasp(mug)", "pour(coffee_machine)",
                   "place(machine_platform)", "filled_coffee(mug)"),
}
"""Ground-truth skeletons; used only by the oracle and plan-skeleton baselines."""

PITCH: Quat = (0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4))
"""Wrist pitch of the side mode: turns the top-down fingers (-z) to point along -x."""


def qmul(a: Quat, b: Quat) -> Quat:
    return p.multiplyTransforms((0, 0, 0), a, (0, 0, 0), b)[1]  # type: ignore[no-any-return]


def roll_quat(angle: float) -> Quat:
    h = 0.5 * angle
    return (math.sin(h), 0.0, 0.0, math.cos(h))


def wrist_quat(mode: str, yaw: float, tilt: float = 0.0) -> Quat:
    """Orientation of the physical gripper body (top-down spec) for a mode, yaw and tilt."""
    if mode == "top":
        return yaw_quat(yaw)
    return qmul(qmul(yaw_quat(yaw), roll_quat(tilt)), PITCH)


def pitched(spec: BodySpec, name: str) -> BodySpec:
    """``spec`` turned by :data:`PITCH` (boxes stay axis-aligned: a 90 degree turn)."""
    parts = tuple(BoxPart((b.half[2], b.half[1], b.half[0]),
                          (b.offset[2], b.offset[1], -b.offset[0])) for b in spec.parts)
    return BodySpec(name, parts, spec.mass, spec.rgba, spec.friction, spec.collide)


SIDE_GRIPPER = pitched(S.GRIPPER, "gripper_side")
SIDE_REGION = pitched(S.GRASP_REGION, "grasp_region_side")
_FAR: Transform = ((0.0, 0.0, -50.0), (0.0, 0.0, 0.0, 1.0))


@dataclass(frozen=True)
class Wrist:
    """Turn the wrist to a mode (at the current position, in free air)."""

    mode: str


@dataclass(frozen=True)
class Grip:
    """Close the fingers; of ``names``, whatever overlaps the finger gap is attached."""

    names: tuple[str, ...]


@dataclass(frozen=True)
class Tilt:
    """Roll the side-mode wrist to ``angle`` about its approach axis."""

    angle: float


KitchenMotion = Move | Release | Settle | Wrist | Grip | Tilt


class KitchenWorld(CollisionWorld):
    """The collision world with one gripper body per wrist mode and tilted-pose checks."""

    def __init__(self, bodies: Mapping[str, BodySpec], margin: float) -> None:
        super().__init__(bodies, S.GRIPPER, margin)
        side = build_body(self.client, SIDE_GRIPPER, *_FAR)
        origin: Transform = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
        self.grippers = {
            "top": (self.gripper, S.GRIPPER, self.gripper_radius),
            "side": (side, SIDE_GRIPPER, spec_radius(SIDE_GRIPPER, origin)),
        }
        self.sensors = {"top": self.add_sensor(S.GRASP_REGION),
                        "side": self.add_sensor(SIDE_REGION)}
        self.mode = "top"

    def set_mode(self, mode: str) -> None:
        if mode != self.mode:
            p.resetBasePositionAndOrientation(self.gripper, *_FAR, physicsClientId=self.client)
            self.gripper, self.gripper_spec, self.gripper_radius = self.grippers[mode]
            self.mode = mode

    def transform_free(self, tf: Transform, held: str | None, held_tf: Transform | None,
                       ignore: Iterable[str] = ()) -> bool:
        """Whether the gripper (current mode) at an arbitrary transform, with what it holds,
        keeps the margin to everything else."""
        clear = self.transform_clearance(tf, held, held_tf, ignore, cap=2 * self.margin,
                                         stop_at=self.margin)
        return clear > self.margin


def build_library() -> SkillLibrary:
    skills = [
        SkillSpec("open", "drawer", *OPEN_BOX, ("dx", "dy", "dz", "pull")),
        SkillSpec("grasp", "mug", *GRASP_BOX, ("gap", "orientation")),
        *(SkillSpec("place", s, *PLACE_BOX, ("dx", "dy")) for s in S.SURFACES),
        SkillSpec("pour", "coffee_machine", *POUR_BOX, ("dx", "dy", "angle")),
        SkillSpec("filled_tea", "mug", goal_for=("get-tea",)),
        SkillSpec("filled_coffee", "mug", goal_for=("get-coffee",)),
    ]
    return SkillLibrary(skills=tuple(skills), tasks=TASKS)


@dataclass
class SkillContext:
    """What a skill's planner may look at: the synced collision world and the live state."""

    poses: Mapping[str, Transform]
    """World poses of the mug and of the drawer's link frame."""
    q: np.ndarray
    mode: str
    held: str | None
    held_tf: Transform | None
    drawer_q: float
    world: KitchenWorld
    planner: MotionPlanner

    def free(self, q: np.ndarray, mode: str, held: str | None = None,
             held_tf: Transform | None = None, ignore: tuple[str, ...] = ()) -> bool:
        self.world.set_mode(mode)
        return self.planner.in_bounds(q) and self.world.pose_free(q, held, held_tf, ignore)

    def line(self, q0: np.ndarray, q1: np.ndarray, mode: str, held: str | None = None,
             held_tf: Transform | None = None, ignore: tuple[str, ...] = ()) -> bool:
        self.world.set_mode(mode)
        return self.planner.in_bounds(q1) and self.world.segment_free(
            q0, q1, held, held_tf, ignore)

    def path(self, q0: np.ndarray, q1: np.ndarray, mode: str) -> list[np.ndarray] | None:
        """A collision-free motion q0 -> q1 in ``mode``, carrying what is held."""
        h, tf, w = self.held, self.held_tf, self.world
        w.set_mode(mode)
        return self.planner.plan(q0, q1, lambda q: w.pose_free(q, h, tf),
                                 lambda a, b: w.segment_free(a, b, h, tf))

    def grasped_at(self, q: np.ndarray, mode: str, names: tuple[str, ...]) -> str | None:
        """What a grip at q would hold: of ``names``, what overlaps the finger gap by at
        least :data:`GRIP_DEPTH` (the executed grip, at the pose the gripper reached,
        takes whatever overlaps it at all)."""
        self.world.set_mode(mode)
        return self.world.overlapping(self.world.sensors[mode], q, names, GRIP_DEPTH)

    def reorient(self, mode: str) -> tuple[list[KitchenMotion], np.ndarray] | None:
        """Motions that bring an empty gripper into ``mode`` and the pose they end at."""
        if mode == self.mode:
            return [], self.q
        up = self.q.copy()
        up[2] = max(up[2], S.SAFE_Z)
        if not self.line(self.q, up, self.mode) or not self.free(up, mode):
            return None
        return [Move((self.q, up)), Wrist(mode)], up


def _up(q: np.ndarray, dz: float) -> np.ndarray:
    out = q.copy()
    out[2] += dz
    return out


def _along(q: np.ndarray, dist: float, dz: float = 0.0) -> np.ndarray:
    """q moved by ``dist`` along the gripper's local +x (away from a side-grasped mug)."""
    out = q.copy()
    out[0] += dist * math.cos(q[3])
    out[1] += dist * math.sin(q[3])
    out[2] += dz
    return out


def folded_yaw(orn: Quat) -> float:
    """The mug's yaw folded into [-pi/4, pi/4] (it is square)."""
    return (quat_yaw(orn) + math.pi / 4) % (math.pi / 2) - math.pi / 4


def upright(orn: Quat) -> bool:
    m = p.getMatrixFromQuaternion(orn)
    return m[8] >= UPRIGHT_COS


def handle_position(drawer_tf: Transform) -> tuple[float, float, float]:
    pos, _ = compose(drawer_tf, (S.HANDLE, (0.0, 0.0, 0.0, 1.0)))
    return pos


def plan_open(ctx: SkillContext, obj: str, theta: np.ndarray) -> list[KitchenMotion] | None:
    dx, dy, dz, pull = (float(v) for v in theta)
    if ctx.held is not None or ctx.drawer_q + pull > S.DRAWER_TRAVEL + 1e-3:
        return None
    hx, hy, hz = handle_position(ctx.poses["drawer"])
    g = np.array([hx + dx, hy + dy, hz + dz, math.pi / 2])
    if not ctx.free(g, "top") or ctx.grasped_at(g, "top", ("drawer",)) is None:
        return None  # (the Grip below attaches what overlaps the finger gap, as here)
    turn = ctx.reorient("top")
    if turn is None:
        return None
    prefix, start = turn
    pre = _up(g, 0.1)
    approach = ctx.path(start, pre, "top")
    if approach is None or not ctx.line(pre, g, "top"):
        return None
    end = g.copy()
    end[0] += pull
    lifted = _up(end, 0.1)
    skip = ("drawer", "mug")
    if not ctx.line(g, end, "top", ignore=skip) or not ctx.line(end, lifted, "top", ignore=skip):
        return None
    return [*prefix, Move(tuple(approach)), Move((pre, g), 0.3), Grip(("drawer",)),
            Move((g, end), 0.2), Release(), Settle(20), Move((end, lifted), 0.3)]


def plan_grasp(ctx: SkillContext, obj: str, theta: np.ndarray) -> list[KitchenMotion] | None:
    if ctx.held is not None:
        return None
    gap = float(theta[0])
    orient = ORIENTATIONS[min(int(theta[1]), len(ORIENTATIONS) - 1)]
    pos, orn = ctx.poses[obj]
    if not upright(orn):
        return None
    yaw = folded_yaw(orn)
    if orient == "top":
        mode = "top"
        g = np.array([pos[0], pos[1], pos[2] + S.MUG_HEIGHT / 2 + gap, yaw])
        pre = _up(g, LIFT)
        lift_path: tuple[np.ndarray, ...] = (_up(g, 0.01), pre)
    else:
        mode = "side"
        yaw = wrap_angle(yaw + SIDE_YAW[orient])
        g = _along(np.array([pos[0], pos[1], pos[2] + SIDE_GRASP_DZ, yaw]), S.MUG_HALF + gap)
        pre = _along(g, 0.1)
        lift_path = (_up(g, 0.004), _up(g, 0.012), _along(g, 0.1, 0.012))
    if not ctx.free(g, mode):
        return None
    turn = ctx.reorient(mode)
    if turn is None:
        return None
    prefix, start = turn
    approach = ctx.path(start, pre, mode)
    if approach is None or not ctx.line(pre, g, mode):
        return None
    target = ctx.grasped_at(g, mode, (obj,))
    if target is None:
        return None  # the fingers would close on nothing
    held_tf = compose(invert(pose_to_transform(g)), ctx.poses[target])
    for a, b in zip(lift_path[:-1], lift_path[1:], strict=True):
        if not ctx.line(a, b, mode, target, held_tf):
            return None
    return [*prefix, Move(tuple(approach)), Move((pre, g), 0.3), Grip((obj,)),
            Move((g, *lift_path), 0.3)]


def gripper_for(obj_target: Transform, held_tf: Transform) -> np.ndarray:
    """Gripper pose q that puts the held object at ``obj_target``."""
    return transform_to_pose(compose(obj_target, invert(held_tf)))


def plan_place(ctx: SkillContext, surface: str, theta: np.ndarray) -> list[KitchenMotion] | None:
    held, tf, mode = ctx.held, ctx.held_tf, ctx.mode
    if held is None or tf is None:
        return None
    (cx, cy), top = S.SURFACES[surface]
    _, horn = compose(pose_to_transform(ctx.q), tf)
    target = ((cx + float(theta[0]), cy + float(theta[1]), top + S.MUG_HEIGHT / 2 + 0.002),
              horn)
    q = gripper_for(target, tf)
    if not ctx.free(q, mode, held, tf):
        return None
    pres = [_up(q, 0.1)] + ([_along(q, 0.12, 0.008)] if mode == "side" else [])
    for pre in pres:
        if ctx.free(pre, mode, held, tf) and ctx.line(pre, q, mode, held, tf):
            approach = ctx.path(ctx.q, pre, mode)
            if approach is not None:
                break
    else:
        return None
    retreat = _up(q, 0.1) if mode == "top" else _along(q, 0.08)
    if not ctx.line(q, retreat, mode, ignore=(held,)):
        return None
    return [Move(tuple(approach)), Move((pre, q), 0.3), Release(), Settle(40),
            Move((q, retreat), 0.3)]


def hopper_center() -> tuple[float, float]:
    return (S.MACHINE_CENTER[0] + S.HOPPER[0], S.MACHINE_CENTER[1] + S.HOPPER[1])


def plan_pour(ctx: SkillContext, container: str, theta: np.ndarray) -> list[KitchenMotion] | None:
    held, tf = ctx.held, ctx.held_tf
    if held is None or tf is None or ctx.mode != "side":
        return None
    dx, dy, angle = (float(v) for v in theta)
    hx, hy = hopper_center()
    _, horn = compose(pose_to_transform(ctx.q), tf)
    q = gripper_for(((hx + dx, hy + dy, S.HOPPER_RIM + POUR_HEIGHT), horn), tf)
    if not ctx.free(q, "side", held, tf):
        return None
    approach = ctx.path(ctx.q, q, "side")
    if approach is None:
        return None
    pos = (float(q[0]), float(q[1]), float(q[2]))
    for frac in (0.25, 0.5, 0.75, 1.0):
        orn = qmul(yaw_quat(float(q[3])), roll_quat(frac * angle))
        if not ctx.world.transform_free((pos, orn), held, tf):
            return None
    return [Move(tuple(approach)), Tilt(angle), Settle(60), Tilt(0.0), Settle(30)]


PLANNERS = {"open": plan_open, "grasp": plan_grasp, "place": plan_place, "pour": plan_pour}
