"""The Tool-Use skills: library, and the motion plan (or infeasibility) of each skill.

Parameters theta, in native units (metres), relative to the skill's object:

* ``grasp(obj)``: top-down grasp at (x, y, z) in the object's frame (x, y rotate with the
  object's yaw), then a 0.1 lift. Boxes: the tool [-0.3, 0.3] x [-0.2, 0.1] x [0.03, 0.05] as
  in the reference; cubes [-0.03, 0.03]^2 x [0.03, 0.05] (the reference box is meant for
  the 0.5-long tool; on a 0.05 cube it would leave under 1% of grasps holding anything).
* ``place(surface)``: put the held object down with its centre at a 2-D offset from the
  surface's centre, offsets in [-0.05, 0.05]^2 (placement ``"offset"``, the paper's). With
  placement ``"centred"`` (the reference environment's) place has no parameters and puts the
  object's centre over the surface's centre.
* ``hook(obj)``: the tool faces front (yaw 0, short arm at the -x end pointing -y). Bring the
  short arm's centre to (sx, sy) from the object, bars 4 mm above the table, then drag by
  (dx, dy); the tool is released at the end. sx in [-0.1, 0], sy in [-0.1, 0.1],
  dx in [0.2, 0.4], dy in [-0.1, 0.1].
* ``poke(obj)``: the tool faces back (yaw pi, free end of the long arm toward -x). Bring the
  tip to (sx, sy, sz) from the object's centre, approaching horizontally, then push by dx
  along x; the tool is released at the end. sx in [0.05, 0.2], sy in [-0.03, 0.03],
  sz in [-0.01, 0.01], dx in [-0.45, -0.3].
* goal skills ``on_target(cube1)`` (task red), ``on_target(cube2)`` (blue) and
  ``on_cube1_on_target(cube2)`` (stack): no parameters, afforded exactly in the goal set.

A skill is infeasible when its precondition fails (grasp needs an empty hand; place, hook
and poke need a held object, hook and poke the tool), when a pose leaves the workspace
(gripper x < -0.4, the virtual wall), when a target pose is in collision, or when no
collision-free motion is found.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from daf.sim.collision import CollisionWorld
from daf.sim.motion import MotionPlanner
from daf.sim.transforms import (
    Transform,
    compose,
    invert,
    pose_to_transform,
    quat_yaw,
    transform_to_pose,
    yaw_quat,
)
from daf.skills import tool_use_scene as S
from daf.skills.library import InvalidActionError, SkillLibrary, SkillSpec
from daf.skills.motions import Close, Motion, Move, Release, Settle

LIFT = 0.1
GRASP_BOX = {"tool": ((-0.3, -0.2, 0.03), (0.3, 0.1, 0.05))}
CUBE_GRASP_BOX = ((-0.03, -0.03, 0.03), (0.03, 0.03, 0.05))
PLACE_BOX = ((-0.05, -0.05), (0.05, 0.05))
HOOK_BOX = ((-0.1, -0.1, 0.2, -0.1), (0.0, 0.1, 0.4, 0.1))
POKE_BOX = ((0.05, -0.03, -0.01, -0.4), (0.2, 0.03, 0.01, -0.1))
SURFACES = ("target", "cube1")
CUBES = ("cube1", "cube2")
HALF_Z = {"cube1": S.CUBE1_HALF[2], "cube2": S.CUBE2_HALF[2], "tool": S.BAR}
HALF_XY = {"cube1": S.CUBE1_HALF[:2], "cube2": S.CUBE2_HALF[:2], "target": S.TARGET_HALF[:2]}
GOAL_Z_TOL = 0.008

TASKS = ("red", "blue", "stack")
SKELETONS: dict[str, tuple[str, ...]] = {
    "red": ("grasp(tool)", "hook(cube1)", "grasp(cube1)", "place(target)", "on_target(cube1)"),
    "blue": ("grasp(tool)", "poke(cube2)", "grasp(cube2)", "place(target)", "on_target(cube2)"),
    "stack": (
        "grasp(tool)", "hook(cube1)", "grasp(cube1)", "place(target)",
        "grasp(tool)", "poke(cube2)", "grasp(cube2)", "place(cube1)",
        "on_cube1_on_target(cube2)",
    ),
}
"""Ground-truth skeletons; used only by the oracle and plan-skeleton baselines."""


PLACEMENTS = ("offset", "centred")
"""How place chooses where to put the object: a 2-D offset parameter, or always centred."""


def build_library(placement: str = "offset") -> SkillLibrary:
    """The Tool-Use skill library; ``placement`` is one of :data:`PLACEMENTS`."""
    if placement not in PLACEMENTS:
        raise InvalidActionError(f"unknown placement {placement!r}; allowed: "
                                 f"{', '.join(PLACEMENTS)}")
    skills: list[SkillSpec] = []
    for obj in ("tool", *CUBES):
        lo, hi = GRASP_BOX.get(obj, CUBE_GRASP_BOX)
        skills.append(SkillSpec("grasp", obj, lo, hi, ("x", "y", "z")))
    for surface in SURFACES:
        skills.append(SkillSpec("place", surface, *PLACE_BOX, ("dx", "dy"))
                      if placement == "offset" else SkillSpec("place", surface))
    for obj in CUBES:
        skills.append(SkillSpec("hook", obj, *HOOK_BOX, ("sx", "sy", "dx", "dy")))
    for obj in CUBES:
        skills.append(SkillSpec("poke", obj, *POKE_BOX, ("sx", "sy", "sz", "dx")))
    skills.append(SkillSpec("on_target", "cube1", goal_for=("red",)))
    skills.append(SkillSpec("on_target", "cube2", goal_for=("blue",)))
    skills.append(SkillSpec("on_cube1_on_target", "cube2", goal_for=("stack",)))
    return SkillLibrary(skills=tuple(skills), tasks=TASKS)


@dataclass
class SkillContext:
    """What a skill's planner may look at: the synced collision world and the live state."""

    poses: Mapping[str, Transform]
    q: np.ndarray
    held: str | None
    held_tf: Transform | None
    world: CollisionWorld
    planner: MotionPlanner
    grasped_at: Callable[[np.ndarray], str | None]
    """Which object a grasp closing at gripper pose q would hold (None: nothing)."""

    def free(self, q: np.ndarray, held: str | None, held_tf: Transform | None,
             ignore: tuple[str, ...] = ()) -> bool:
        return self.planner.in_bounds(q) and self.world.pose_free(q, held, held_tf, ignore)

    def line(self, q0: np.ndarray, q1: np.ndarray, held: str | None,
             held_tf: Transform | None, ignore: tuple[str, ...] = ()) -> bool:
        return self.planner.in_bounds(q1) and self.world.segment_free(
            q0, q1, held, held_tf, ignore)

    def path(self, q1: np.ndarray) -> list[np.ndarray] | None:
        """A collision-free motion from the current pose to q1, carrying what is held."""
        h, tf = self.held, self.held_tf
        return self.planner.plan(
            self.q, q1,
            lambda q: self.world.pose_free(q, h, tf),
            lambda a, b: self.world.segment_free(a, b, h, tf),
        )


def _up(q: np.ndarray, dz: float) -> np.ndarray:
    out = q.copy()
    out[2] += dz
    return out


def object_yaw(name: str, tf: Transform) -> float:
    """Yaw that a grasp aligns with: the tool's yaw; a cube's yaw folded into [-pi/4, pi/4]."""
    yaw = quat_yaw(tf[1])
    if name == "tool":
        return yaw
    return (yaw + math.pi / 4) % (math.pi / 2) - math.pi / 4


def gripper_for(obj_target: Transform, held_tf: Transform) -> np.ndarray:
    """Gripper pose that puts the held object at ``obj_target`` (gripper stays top-down)."""
    g = compose(obj_target, invert(held_tf))
    q = transform_to_pose(g)
    return q


def plan_grasp(ctx: SkillContext, obj: str, theta: np.ndarray) -> list[Motion] | None:
    if ctx.held is not None:
        return None
    pos, orn = ctx.poses[obj]
    yaw = object_yaw(obj, (pos, orn))
    c, s = math.cos(yaw), math.sin(yaw)
    x, y, z = (float(v) for v in theta)
    g = np.array([pos[0] + c * x - s * y, pos[1] + s * x + c * y, pos[2] + z, yaw])
    pre = _up(g, LIFT)
    if not ctx.free(g, None, None):
        return None
    approach = ctx.path(pre)
    if approach is None or not ctx.line(pre, g, None, None):
        return None
    target = ctx.grasped_at(g)
    held_tf = None
    if target is not None:
        held_tf = compose(invert(pose_to_transform(g)), ctx.poses[target])
    # the grasped object rests on something at g: check the lift from just above contact
    if not ctx.line(_up(g, 0.01), pre, target, held_tf):
        return None
    return [Move(tuple(approach)), Move((pre, g), 0.4), Close(), Move((g, pre), 0.4)]


def plan_place(ctx: SkillContext, surface: str, theta: np.ndarray) -> list[Motion] | None:
    held, held_tf = ctx.held, ctx.held_tf
    if held is None or held_tf is None or held == surface:
        return None
    spos, _ = ctx.poses[surface]
    top = spos[2] + (S.TARGET_HALF[2] if surface == "target" else HALF_Z[surface])
    _, horn = compose(pose_to_transform(ctx.q), held_tf)
    dx, dy = (float(theta[0]), float(theta[1])) if len(theta) else (0.0, 0.0)  # centred: none
    obj_target = ((spos[0] + dx, spos[1] + dy,
                   top + HALF_Z.get(held, 0.03) + 0.003), horn)
    q = gripper_for(obj_target, held_tf)
    pre = _up(q, LIFT)
    if not ctx.free(q, held, held_tf):
        return None
    approach = ctx.path(pre)
    if approach is None or not ctx.line(pre, q, held, held_tf):
        return None
    if not ctx.line(q, pre, None, None, ignore=(held,)):
        return None
    return [Move(tuple(approach)), Move((pre, q), 0.4), Release(), Settle(40),
            Move((q, pre), 0.4)]


def _stroke(ctx: SkillContext, obj: str, tool_start: Transform, pre: Transform,
            tool_end: Transform) -> list[Motion] | None:
    """Shared by hook and poke: approach with the tool, stroke through ``obj``, let go."""
    if ctx.held != "tool" or ctx.held_tf is None:
        return None
    tf = ctx.held_tf
    q_s, q_pre, q_e = (gripper_for(t, tf) for t in (tool_start, pre, tool_end))
    if not ctx.free(q_s, "tool", tf) or not ctx.free(q_pre, "tool", tf):
        return None
    approach = ctx.path(q_pre)
    if approach is None or not ctx.line(q_pre, q_s, "tool", tf):
        return None
    if not ctx.line(q_s, q_e, "tool", tf, ignore=(obj,)):
        return None
    retreat = _up(q_e, LIFT)
    if not ctx.line(q_e, retreat, None, None, ignore=("tool", obj)):
        return None
    return [Move(tuple(approach)), Move((q_pre, q_s), 0.4), Move((q_s, q_e), 0.25),
            Release(), Settle(20), Move((q_e, retreat), 0.4)]


def plan_hook(ctx: SkillContext, obj: str, theta: np.ndarray) -> list[Motion] | None:
    sx, sy, dx, dy = (float(v) for v in theta)
    opos, _ = ctx.poses[obj]
    z = S.BAR + S.TOOL_CARRY_CLEARANCE
    center = (opos[0] + sx - S.SHORT_CENTER[0], opos[1] + sy - S.SHORT_CENTER[1], z)
    front = yaw_quat(0.0)
    start = (center, front)
    pre = ((center[0], center[1], z + LIFT), front)
    end = ((center[0] + dx, center[1] + dy, z), front)
    return _stroke(ctx, obj, start, pre, end)


def plan_poke(ctx: SkillContext, obj: str, theta: np.ndarray) -> list[Motion] | None:
    sx, sy, sz, dx = (float(v) for v in theta)
    opos, _ = ctx.poses[obj]
    tip = (opos[0] + sx, opos[1] + sy, max(opos[2] + sz, S.BAR + 0.001))
    center = (tip[0] + S.TIP[0], tip[1], tip[2])  # yaw pi: the tip points to -x
    back = yaw_quat(math.pi)
    start = (center, back)
    out = max(0.02, S.PIPE_CENTER[0] + S.PIPE_HALF_LEN + 0.03 - tip[0])
    pre = ((center[0] + out, center[1], center[2]), back)
    end = ((center[0] + dx, center[1], center[2]), back)
    return _stroke(ctx, obj, start, pre, end)


def _rests_on(poses: Mapping[str, Transform], obj: str, base: str, base_top: float) -> bool:
    opos, _ = poses[obj]
    bpos, _ = poses[base]
    hx, hy = HALF_XY[base]
    return (abs(opos[0] - bpos[0]) <= hx and abs(opos[1] - bpos[1]) <= hy
            and abs(opos[2] - HALF_Z[obj] - base_top) <= GOAL_Z_TOL)


def goal_holds(skill: SkillSpec, poses: Mapping[str, Transform], held: str | None) -> bool:
    """Affordance of a goal skill: whether the state is in its goal set."""
    target_top = S.TARGET_HALF[2] * 2
    if skill.skill_type == "on_target":
        return held != skill.obj and _rests_on(poses, skill.obj, "target", target_top)
    if skill.skill_type == "on_cube1_on_target":
        if held in ("cube1", "cube2") or not _rests_on(poses, "cube1", "target", target_top):
            return False
        return _rests_on(poses, "cube2", "cube1", poses["cube1"][0][2] + HALF_Z["cube1"])
    raise ValueError(f"{skill.name} is not a goal skill")


def cube_progress(poses: Mapping[str, Transform]) -> tuple[bool, bool]:
    """Whether red has been pulled across the virtual wall, and whether blue is still in its
    pipe (the parts of ``ToolUseEnv.exploration_cell`` that no goal skill answers)."""
    red, blue = poses["cube1"][0], poses["cube2"][0]
    in_pipe = (abs(blue[0] - S.PIPE_CENTER[0]) < S.PIPE_HALF_LEN
               and abs(blue[1] - S.PIPE_CENTER[1]) < S.PIPE_INNER_HALF_W + S.PIPE_WALL)
    return bool(red[0] > S.WALL_X), bool(in_pipe)


PLANNERS = {"grasp": plan_grasp, "place": plan_place, "hook": plan_hook, "poke": plan_poke}
