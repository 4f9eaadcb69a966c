"""The Tool-Use domain: hook a red cube across a virtual wall, poke a blue cube out of a pipe.

Tasks ``red``, ``blue``, ``stack`` and the mixture ``tool-use`` (red or blue drawn per
episode, the paper's joint setting). The scene is in :mod:`daf.skills.tool_use_scene`, the
skills in :mod:`daf.skills.tool_use`. Execution is physical: a free-floating gripper is
driven along its planned path by a constraint, a grasp attaches the object overlapping the
space between its fingers, and hooking, poking, dropping and stacking are left to the
physics.

State observation (30 floats): for tool, cube1, cube2 the position (3) and orientation
quaternion xyzw with w >= 0 (4); the gripper's position (3) and (sin, cos) of its yaw (2);
a one-hot of what is held (nothing, tool, cube1, cube2). With ``features="relative"``
(beyond the paper) 43 object-relative floats follow (:mod:`daf.envs.tool_use_features`).

``placement="offset"`` (the default, the paper's) gives place a 2-D offset on the surface;
``placement="centred"`` (the reference environment's) a fixed centred placement, no
parameters.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pybullet as p

from daf.envs.physical import PhysicalSkillEnv
from daf.envs.tool_use_features import FEATURES, RELATIVE_DIM, WORLD_DIM, with_relative
from daf.sim.bodies import build_body
from daf.sim.camera import Camera, render
from daf.sim.collision import CollisionWorld
from daf.sim.gripper import DrivenGripper
from daf.sim.motion import MotionConfig, MotionPlanner
from daf.sim.transforms import Transform, compose, invert, pose_to_transform, transform_to_pose
from daf.skills import tool_use as K
from daf.skills import tool_use_scene as S
from daf.skills.library import InvalidActionError, SkillLibrary, SkillSpec
from daf.skills.motions import Close, Motion, Move, Release, Settle

DT = 1.0 / 240.0
HOME = np.array([0.1, 0.0, S.SAFE_Z, 0.0])
HELD_ORDER = (None, "tool", "cube1", "cube2")
BODIES = (S.TABLE, S.PIPE, S.TARGET, S.TOOL, S.CUBE1, S.CUBE2)
"""The bodies the collision world mirrors, in build order."""
CAMERA = Camera(eye=(0.95, 0.0, 1.15), target=(0.0, 0.0, 0.0), fov=55.0)


@dataclass
class Snapshot:
    """A saved world state (privileged access for oracles)."""

    state_id: int
    held: str | None
    held_tf: Transform | None
    steps: int


class ToolUseEnv(PhysicalSkillEnv):
    """Gymnasium env of the Tool-Use domain (see the module docstring)."""

    task_mixtures: ClassVar[dict[str, tuple[str, ...]]] = {
        "tool-use": ("red", "blue"), "tool-use-stack": ("red", "blue", "stack")}
    default_budgets: ClassVar[dict[str, int]] = {"red": 10, "blue": 10, "stack": 15}
    skeletons: ClassVar[dict[str, tuple[str, ...]]] = K.SKELETONS
    skill_planners = K.PLANNERS
    """Ground-truth skeletons (for the oracle, the plan-skeleton baseline and config checks)."""

    def __init__(self, task: str = "tool-use", obs: str = "state",
                 step_budget: int | None = None, image_size: int = 128,
                 render_mode: str | None = "rgb_array",
                 motion: MotionConfig | None = None, features: str = "world",
                 placement: str = "offset") -> None:
        if features not in FEATURES:
            raise InvalidActionError(f"unknown features {features!r}; allowed: "
                                     f"{', '.join(FEATURES)}")
        if features != "world" and obs != "state":
            raise InvalidActionError(f"features={features!r} describes the state observation; "
                                     f"use obs='state' with it (got obs={obs!r})")
        self.features = features
        self.placement = placement  # checked by K.build_library, called from the base's __init__
        super().__init__(task, obs, step_budget, image_size, render_mode)
        self._init_physics()
        specs = {s.name: s for s in BODIES}
        self.world = CollisionWorld(specs, S.GRIPPER, margin=0.001)
        for name in ("table", "pipe", "target"):
            self.world.sync({name: self._pose(name)})
        self.sensor = self.world.add_sensor(S.GRASP_REGION)
        if motion is not None and not isinstance(motion, MotionConfig):
            raise InvalidActionError(f"motion must be a daf.sim.motion.MotionConfig or None, "
                                     f"got {motion!r}")
        self.planner = MotionPlanner(motion or MotionConfig())
        self._masses = {s.name: s.mass for s in (S.TOOL, S.CUBE1, S.CUBE2)}

    def _build_scene(self) -> DrivenGripper:
        c = self.client
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setTimeStep(DT, physicsClientId=c)
        p.setPhysicsEngineParameter(numSolverIterations=150, physicsClientId=c)
        self.ids = {spec.name: build_body(c, spec, (0.0, 0.0, -5.0 - i))
                    for i, spec in enumerate(BODIES)}
        p.resetBasePositionAndOrientation(self.ids["table"], (0, 0, 0), (0, 0, 0, 1),
                                          physicsClientId=c)
        p.resetBasePositionAndOrientation(self.ids["pipe"], (*S.PIPE_CENTER, 0.0), (0, 0, 0, 1),
                                          physicsClientId=c)
        p.resetBasePositionAndOrientation(self.ids["target"], (*S.TARGET_CENTER, S.TARGET_HALF[2]),
                                          (0, 0, 0, 1), physicsClientId=c)
        build_body(c, S.WALL_MARKER, (S.WALL_X, 0.0, 0.0006))
        self.gripper = build_body(c, S.GRIPPER, tuple(HOME[:3]))  # type: ignore[arg-type]
        return DrivenGripper(c, self.gripper, S.GRIPPER.mass, pose_to_transform(HOME), DT)

    def _build_library(self) -> SkillLibrary:
        return K.build_library(self.placement)

    # ------------------------------------------------------------------ state
    def _pose(self, name: str) -> Transform:
        pos, orn = p.getBasePositionAndOrientation(self.ids[name], physicsClientId=self.client)
        return (tuple(pos), tuple(orn))  # type: ignore[return-value]

    def poses(self) -> dict[str, Transform]:
        """World poses of the objects (movable ones and the target)."""
        return {name: self._pose(name) for name in (*S.MOVABLE, "target")}

    def gripper_pose(self) -> np.ndarray:
        pos, orn = p.getBasePositionAndOrientation(self.gripper, physicsClientId=self.client)
        return transform_to_pose((tuple(pos), tuple(orn)))  # type: ignore[arg-type]

    def _state_dim(self) -> int:
        return WORLD_DIM + (RELATIVE_DIM if self.features == "relative" else 0)

    def _state(self) -> np.ndarray:
        out: list[float] = []
        for name in S.MOVABLE:
            pos, orn = self._pose(name)
            quat = np.asarray(orn) * (1.0 if orn[3] >= 0 else -1.0)
            out += [*pos, *quat.tolist()]
        q = self.gripper_pose()
        out += [q[0], q[1], q[2], float(np.sin(q[3])), float(np.cos(q[3]))]
        out += [1.0 if self.held == h else 0.0 for h in HELD_ORDER]
        state = np.asarray(out, dtype=np.float32)
        return with_relative(state) if self.features == "relative" else state

    def _reset_world(self, rng: np.random.Generator, task: str) -> None:
        c = self.client
        self._rebuild_scene()
        tool_xy = np.asarray(S.TOOL_START) + rng.uniform(-0.02, 0.02, 2)
        starts = {
            "tool": ((*tool_xy, S.BAR + 1e-4), p.getQuaternionFromEuler(
                (0, 0, rng.uniform(-0.1, 0.1)))),
            "cube1": ((rng.uniform(*S.CUBE1_X), rng.uniform(*S.CUBE1_Y), S.CUBE1_HALF[2] + 1e-4),
                      (0, 0, 0, 1)),
            "cube2": ((rng.uniform(*S.CUBE2_X), S.CUBE2_Y, S.PIPE_WALL + S.CUBE2_HALF[2] + 1e-4),
                      (0, 0, 0, 1)),
        }
        for name, (pos, orn) in starts.items():
            p.resetBasePositionAndOrientation(self.ids[name], pos, orn, physicsClientId=c)
            p.resetBaseVelocity(self.ids[name], (0, 0, 0), (0, 0, 0), physicsClientId=c)
        self._set_gripper(HOME)
        self._step_physics(10)
        self._version += 1

    # ------------------------------------------------------------ affordance
    def _context(self) -> K.SkillContext:
        poses = self.poses()
        self.world.sync({n: poses[n] for n in S.MOVABLE})
        return K.SkillContext(
            poses=poses, q=self.gripper_pose(), held=self.held, held_tf=self.held_tf,
            world=self.world, planner=self.planner,
            grasped_at=lambda q: self.world.overlapping(self.sensor, q, S.MOVABLE),
        )

    def _goal_holds(self, spec: SkillSpec) -> bool:
        return K.goal_holds(spec, self.poses(), self.held)

    # ------------------------------------------------------------- execution
    def _run(self, motion: Motion) -> None:
        if isinstance(motion, Move):
            radius = self.world.reach(self.held, self.held_tf)
            self.hand.follow(motion.waypoints, motion.speed, radius, self._drive_to)
        elif isinstance(motion, Close):
            q = self.gripper_pose()
            self.world.sync({n: self._pose(n) for n in S.MOVABLE})
            target = self.world.overlapping(self.sensor, q, S.MOVABLE)
            if target is not None:
                self._attach(target)
        elif isinstance(motion, Release):
            self._release()
        elif isinstance(motion, Settle):
            self._step_physics(motion.steps)

    def _drive_to(self, q: np.ndarray) -> None:
        self.hand.drive_to(*pose_to_transform(q))

    def _set_gripper(self, q: np.ndarray) -> None:
        self.hand.reset_to(*pose_to_transform(q))

    def _attach(self, name: str, rel: Transform | None = None) -> None:
        """Hold ``name`` where it is now (or at ``rel`` in the gripper frame, on restore)."""
        if rel is None:
            rel = compose(invert(pose_to_transform(self.gripper_pose())), self._pose(name))
        self.hand.attach(self.ids[name], -1, rel, self._masses[name])
        self.held, self.held_tf = name, rel

    # ------------------------------------------------------------- rendering
    def _render_rgb(self, width: int, height: int) -> np.ndarray:
        return render(self.client, CAMERA, width, height)

    def render_top_down(self, size: int = 256, center: tuple[float, float] = (0.05, 0.0),
                        half_width: float = 0.75) -> tuple[np.ndarray, tuple[float, ...]]:
        """A near-orthographic top-down frame and its extent in world coordinates.

        Returns ``(image, (y_left, y_right, x_bottom, x_top))``: image columns run along world
        y, rows along world x (top row = ``x_top``), ready for ``imshow(extent=...)``.
        """
        height = 8.0
        fov = 2.0 * float(np.degrees(np.arctan(half_width / height)))
        cam = Camera(eye=(center[0], center[1], height), target=(center[0], center[1], 0.0),
                     up=(1.0, 0.0, 0.0), fov=fov, near=height - 0.5, far=height + 0.5)
        img = render(self.client, cam, size, size)
        # with up = +x the image's right is world -y: flip columns so y grows to the right
        img = np.ascontiguousarray(img[:, ::-1])
        cx, cy = center
        return img, (cy - half_width, cy + half_width, cx - half_width, cx + half_width)

    # ------------------------------------------------------ privileged access
    def save_state(self) -> Snapshot:
        """Snapshot the world (for oracles and tests); restore with :meth:`restore_state`."""
        sid = p.saveState(physicsClientId=self.client)
        return Snapshot(sid, self.held, self.held_tf, self.steps)

    def restore_state(self, snap: Snapshot) -> None:
        self._release()
        p.restoreState(stateId=snap.state_id, physicsClientId=self.client)
        if snap.held is not None:
            # the grasp constraint is not part of PyBullet's saved state: rebuild it
            self._attach(snap.held, snap.held_tf)
        self._drive_to(self.gripper_pose())
        self.steps = snap.steps
        self._version += 1

    def info_extra(self) -> dict[str, Any]:
        return {"held": self.held}

    def exploration_cell(self) -> tuple[int, ...]:
        """(what is held, red: beyond the wall / across it / on the target, blue: in its
        pipe / out / on the target / on red on the target)."""
        across, in_pipe = K.cube_progress(self.poses())
        red = 2 if self.goal_reached("red") else int(across)
        blue = (2 if self.goal_reached("blue") else 3 if self.goal_reached("stack")
                else int(not in_pipe))
        return (HELD_ORDER.index(self.held), red, blue)

