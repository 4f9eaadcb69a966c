"""The Kitchen domain: fetch the mug from the drawer, re-grasp it, get tea or coffee.

Tasks ``get-tea``, ``get-coffee`` and the mixture ``kitchen`` (one of the two drawn per
episode, the paper's joint setting). The scene is in :mod:`daf.skills.kitchen_scene`, the
skills in :mod:`daf.skills.kitchen`. Execution is physical, as in Tool-Use: a free-floating
gripper driven along its planned path by a constraint (with gravity compensation), a grasp
attaches what overlaps the finger gap (the mug, or the drawer's link at its handle), the
drawer slides on a prismatic joint, and beads fall, pour and spill under the physics.

Beads and dispensers. Every source (tea dispenser, bean dispenser, coffee machine) owns 10
beads resting apart on a hidden floor (its reservoir). After each executed skill, a source
whose tap has an upright mug standing under it (its pad under the mug, the nozzle over the
mug's opening, at least 0.01 inside the inner walls, the mug not held) releases its
remaining beads one by one from just below the nozzle; they fall into the mug (or not)
under the physics. The coffee machine releases coffee only while 5 or more beans lie in its
hopper. Released beads never return to a reservoir. The table stands on a floor 0.75 below
its top (collision only, unseen): a mug or bead falling off the table comes to rest there.
After each executed skill the released beads that have fallen off the table are spilled:
moved to a hidden spill tray, never released again, and counted in ``info["spilled"]`` (per
kind, over the episode). Before that, the physics runs on until the mug and the drawer are
at rest (at most 2 s), so every skill is decided on a world at rest.

State observation (28 floats): the mug's position (3) and quaternion xyzw with w >= 0 (4);
the drawer's opening (1); the gripper's position (3), (sin, cos) of its yaw (2) and wrist
mode (1: side); a one-hot of what is held (nothing, mug); and for each of mug, coffee
machine, tea dispenser, bean dispenser the number of coffee, bean and tea beads it contains
(12; a dispenser contains its unreleased beads, the machine its hopper and its unreleased
coffee). Image observation: RGB from a fixed camera, one of :data:`CAMERAS` (the
``camera`` argument). ``bead_view_scale`` s (beyond the paper, default 1) draws every bead
as a sphere of s times its radius in the frames; the physics, the counts and the features
are those of the real beads (radius 0.0075, the reference's 0.015 diameter), so only what
a camera sees changes. The beads' bookkeeping is :class:`~daf.envs.kitchen_beads.KitchenBeads`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import pybullet as p

from daf.envs.kitchen_beads import KitchenBeads
from daf.envs.kitchen_layout import (  # noqa: F401 (the env's constants, re-exported)
    CAMERA,
    CAMERAS,
    COUNTED,
    DT,
    HOLDS_MUG,
    HOME,
    MAX_BEAD_VIEW_SCALE,
    MAX_SETTLE_STEPS,
    MIN_BEANS,
    MOTION,
    MUG_POSITION,
    MUG_QUATERNION,
    PLACED,
    POSE_FEATURES,
    REST_SPEED,
    REST_SPIN,
    SIDE_MODE,
    STATE_DIM,
    TAPS,
    count_column,
    mug_under_tap,
)
from daf.envs.physical import PhysicalSkillEnv
from daf.sim.articulated import build_prismatic_body, build_sphere
from daf.sim.bodies import build_body
from daf.sim.camera import render
from daf.sim.gripper import DrivenGripper
from daf.sim.motion import MotionConfig, MotionPlanner
from daf.sim.transforms import Transform, compose, invert, quat_yaw
from daf.skills import kitchen as K
from daf.skills import kitchen_scene as S
from daf.skills.library import InvalidActionError, SkillLibrary, SkillSpec
from daf.skills.motions import Move, Release, Settle


@dataclass
class Snapshot:
    """A saved world state (privileged access for oracles)."""

    state_id: int
    held: str | None
    held_tf: Transform | None
    mode: str
    released: dict[str, int] = field(default_factory=dict)
    steps: int = 0
    spilled: dict[str, list[int]] = field(default_factory=dict)


class KitchenEnv(KitchenBeads, PhysicalSkillEnv):
    """Gymnasium env of the Kitchen domain (see the module docstring)."""

    task_mixtures: ClassVar[dict[str, tuple[str, ...]]] = {"kitchen": ("get-tea", "get-coffee")}
    default_budgets: ClassVar[dict[str, int]] = {"get-tea": 10, "get-coffee": 15}
    skeletons: ClassVar[dict[str, tuple[str, ...]]] = K.SKELETONS
    skill_planners = K.PLANNERS

    def __init__(self, task: str = "kitchen", obs: str = "state",
                 step_budget: int | None = None, image_size: int = 128,
                 render_mode: str | None = "rgb_array",
                 motion: MotionConfig | None = None, camera: str = "front",
                 bead_view_scale: float = 1.0) -> None:
        if camera not in CAMERAS:
            raise InvalidActionError(
                f"unknown camera {camera!r}; allowed: {', '.join(CAMERAS)}")
        self.camera = CAMERAS[camera]
        if (isinstance(bead_view_scale, bool) or not isinstance(bead_view_scale, int | float)
                or not 1.0 <= bead_view_scale <= MAX_BEAD_VIEW_SCALE):
            raise InvalidActionError(
                f"bead_view_scale must be a number in [1, {MAX_BEAD_VIEW_SCALE:g}], "
                f"got {bead_view_scale!r}")
        self.bead_view_scale = float(bead_view_scale)
        super().__init__(task, obs, step_budget, image_size, render_mode)
        self._init_physics()
        specs = {n: spec for n, (spec, _) in PLACED.items()}
        specs.update(cabinet=S.CABINET, drawer=S.DRAWER, mug=S.MUG)
        self.world = K.KitchenWorld(specs, margin=0.001)
        self.world.sync({n: ((pos[0], pos[1], pos[2]), (0.0, 0.0, 0.0, 1.0))
                         for n, (_, pos) in PLACED.items()})
        self.world.sync({"cabinet": (S.CAB_POS, (0.0, 0.0, 0.0, 1.0))})
        self.planner = MotionPlanner(motion or MOTION)
        self.mode = "top"
        self.tilt = 0.0
        self._yaw = 0.0

    def _build_scene(self) -> DrivenGripper:
        c = self.client
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setTimeStep(DT, physicsClientId=c)
        p.setPhysicsEngineParameter(numSolverIterations=100, physicsClientId=c)
        self.ids = {n: build_body(c, spec, pos) for n, (spec, pos) in PLACED.items()}
        self.cabinet = build_prismatic_body(c, S.CABINET, S.DRAWER, S.CAB_POS, S.DRAWER_OFFSET,
                                            (1.0, 0.0, 0.0), (0.0, S.DRAWER_TRAVEL))
        self.ids["mug"] = build_body(c, S.MUG, (0.0, 0.0, -3.0))
        build_body(c, S.PARK_FLOOR, S.PARK)
        self.beads: dict[str, list[int]] = {}
        for k, kind in enumerate(("tea", "bean", "coffee")):
            self.beads[kind] = [
                build_sphere(c, S.BEAD_RADIUS, S.BEAD_MASS, S.BEAD_RGBA[kind],
                             self._park_pos(k, i),
                             visual_radius=S.BEAD_RADIUS * self.bead_view_scale)
                for i in range(S.BEADS_PER_SOURCE)]
        self.released = {kind: 0 for kind in self.beads}
        self.spilled: dict[str, list[int]] = {kind: [] for kind in self.beads}
        self.gripper = build_body(c, S.GRIPPER, tuple(HOME[:3]))  # type: ignore[arg-type]
        # built last, so the other bodies keep their ids (and the physics on the table its
        # order of bodies): collision only, frames show no floor
        floor = p.createCollisionShape(p.GEOM_BOX, halfExtents=S.FLOOR_HALF,
                                       physicsClientId=c)
        self.floor = p.createMultiBody(0.0, floor, -1, (0.0, 0.0, S.FLOOR_Z - S.FLOOR_HALF[2]),
                                       physicsClientId=c)
        p.changeDynamics(self.floor, -1, lateralFriction=0.8, rollingFriction=0.01,
                         spinningFriction=0.01, physicsClientId=c)
        home = ((float(HOME[0]), float(HOME[1]), float(HOME[2])), (0.0, 0.0, 0.0, 1.0))
        return DrivenGripper(c, self.gripper, S.GRIPPER.mass, home, DT)

    def _build_library(self) -> SkillLibrary:
        return K.build_library()

    @staticmethod
    def _park_pos(k: int, i: int) -> tuple[float, float, float]:
        return (S.PARK[0] + 0.05 * i, S.PARK[1] + 0.1 * k, S.PARK[2] + S.BEAD_RADIUS + 1e-4)

    # ------------------------------------------------------------------ state
    def _pose(self, name: str) -> Transform:
        if name == "drawer":
            st = p.getLinkState(self.cabinet, 0, physicsClientId=self.client)
            return (tuple(st[4]), tuple(st[5]))  # type: ignore[return-value]
        pos, orn = p.getBasePositionAndOrientation(self.ids[name], physicsClientId=self.client)
        return (tuple(pos), tuple(orn))  # type: ignore[return-value]

    def poses(self) -> dict[str, Transform]:
        """World poses of the mug and of the drawer's link frame."""
        return {"mug": self._pose("mug"), "drawer": self._pose("drawer")}

    def drawer_opening(self) -> float:
        return float(p.getJointState(self.cabinet, 0, physicsClientId=self.client)[0])

    def gripper_pose(self) -> np.ndarray:
        """q = (x, y, z, yaw) of the gripper (yaw of its wrist frame, tilt assumed 0)."""
        pos, orn = p.getBasePositionAndOrientation(self.gripper, physicsClientId=self.client)
        if self.mode == "side":
            orn = K.qmul(orn, invert(((0, 0, 0), K.PITCH))[1])
        return np.array([pos[0], pos[1], pos[2], quat_yaw(orn)])  # type: ignore[arg-type]

    def _state_dim(self) -> int:
        return STATE_DIM

    def _state(self) -> np.ndarray:
        pos, orn = self._pose("mug")
        quat = np.asarray(orn) * (1.0 if orn[3] >= 0 else -1.0)
        q = self.gripper_pose()
        # columns named by MUG_POSITION, MUG_QUATERNION, SIDE_MODE, HOLDS_MUG (test_kitchen)
        out = [*pos, *quat.tolist(), self.drawer_opening(), q[0], q[1], q[2],
               math.sin(q[3]), math.cos(q[3]), float(self.mode == "side"),
               float(self.held is None), float(self.held == "mug")]
        counts = self.bead_counts()
        for name in COUNTED:
            out += [float(counts[name][k]) for k in S.BEAD_KINDS]
        return np.asarray(out, dtype=np.float32)

    def _reset_world(self, rng: np.random.Generator, task: str) -> None:
        c = self.client
        self._rebuild_scene()  # drawer closed, beads parked, nothing held
        drawer = self._pose("drawer")
        jitter = rng.uniform(-0.008, 0.008, 2)
        mug = (drawer[0][0] + jitter[0], drawer[0][1] + jitter[1],
               drawer[0][2] + S.MUG_HEIGHT / 2 + 1e-4)
        yaw = rng.uniform(-0.1, 0.1)
        p.resetBasePositionAndOrientation(self.ids["mug"], mug,
                                          p.getQuaternionFromEuler((0, 0, yaw)),
                                          physicsClientId=c)
        p.resetBaseVelocity(self.ids["mug"], (0, 0, 0), (0, 0, 0), physicsClientId=c)
        self.mode, self.tilt = "top", 0.0
        self._set_gripper(HOME)
        self._step_physics(10)
        self._version += 1

    # ------------------------------------------------------------ affordance
    def _context(self) -> K.SkillContext:
        poses = self.poses()
        self.world.sync(poses)
        return K.SkillContext(poses=poses, q=self.gripper_pose(), mode=self.mode,
                              held=self.held, held_tf=self.held_tf,
                              drawer_q=self.drawer_opening(), world=self.world,
                              planner=self.planner)

    def _goal_holds(self, spec: SkillSpec) -> bool:
        kind = "tea" if spec.skill_type == "filled_tea" else "coffee"
        return self.bead_counts()["mug"][kind] >= K.FILLED

    def _after_execute(self) -> None:
        self._dispense()
        self._settle()
        self._collect_spilled()

    def _at_rest(self) -> bool:
        c = self.client
        v, w = p.getBaseVelocity(self.ids["mug"], physicsClientId=c)
        drawer_v = p.getJointState(self.cabinet, 0, physicsClientId=c)[1]
        return (float(np.linalg.norm(v)) < REST_SPEED and float(np.linalg.norm(w)) < REST_SPIN
                and abs(drawer_v) < REST_SPEED)

    def _settle(self) -> None:
        """Step the physics until the mug and the drawer are at rest (at most
        :data:`MAX_SETTLE_STEPS`), so that the next skill is decided on the world it will
        act in: a mug put down over an edge decided upright while still tipping would be
        "graspable" and gone by the time the fingers close on it."""
        for _ in range(MAX_SETTLE_STEPS // 10):
            if self._at_rest():
                return
            self._step_physics(10)

    # ------------------------------------------------------------- execution
    def _run(self, motion: K.KitchenMotion) -> None:
        if isinstance(motion, Move):
            radius = self.world.grippers[self.mode][2] + 0.1
            self.hand.follow(motion.waypoints, motion.speed, radius, self._drive_to)
        elif isinstance(motion, K.Wrist):
            q = self.gripper_pose()
            start = K.wrist_quat(self.mode, float(q[3]))
            goal = K.wrist_quat(motion.mode, float(q[3]))
            for i in range(1, 61):
                self._drive(q[:3], p.getQuaternionSlerp(start, goal, i / 60))
                self._step_physics(1)
            self.mode = motion.mode
            self._step_physics(10)
        elif isinstance(motion, K.Tilt):
            q = self.gripper_pose_tilted()
            n = max(1, int(abs(motion.angle - self.tilt) / (2.0 * DT)))
            t0 = self.tilt
            for i in range(1, n + 1):
                self.tilt = t0 + (motion.angle - t0) * i / n
                self._drive(q[:3], K.wrist_quat(self.mode, float(q[3]), self.tilt))
                self._step_physics(1)
        elif isinstance(motion, K.Grip):
            q = self.gripper_pose()
            self.world.sync(self.poses())
            target = self.world.overlapping(self.world.sensors[self.mode], q, motion.names)
            if target is not None:
                self._attach(target)
        elif isinstance(motion, Release):
            self._release()
        elif isinstance(motion, Settle):
            self._step_physics(motion.steps)

    def gripper_pose_tilted(self) -> np.ndarray:
        """q of the gripper while tilting: its commanded position and wrist yaw."""
        pos, _ = p.getBasePositionAndOrientation(self.gripper, physicsClientId=self.client)
        return np.array([*pos, self._yaw])

    def _drive(self, pos: Any, orn: Any) -> None:
        self.hand.drive_to(pos, orn)

    def _drive_to(self, q: np.ndarray) -> None:
        self._yaw = float(q[3])
        self._drive(q[:3], K.wrist_quat(self.mode, float(q[3]), self.tilt))

    def _set_gripper(self, q: np.ndarray) -> None:
        orn = K.wrist_quat(self.mode, float(q[3]))
        p.resetBasePositionAndOrientation(self.gripper, tuple(q[:3]), orn,
                                          physicsClientId=self.client)
        p.resetBaseVelocity(self.gripper, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)
        self._drive_to(q)  # with the current tilt, as before a skill

    def _live_tf(self) -> Transform:
        pos, orn = p.getBasePositionAndOrientation(self.gripper, physicsClientId=self.client)
        return (tuple(pos), tuple(orn))  # type: ignore[return-value]

    def _attach(self, name: str) -> None:
        body, link = (self.cabinet, 0) if name == "drawer" else (self.ids[name], -1)
        rel = compose(invert(self._live_tf()), self._pose(name))
        self.hand.attach(body, link, rel, S.MUG.mass if name == "mug" else 0.0)
        self.held = name
        q = self.gripper_pose()
        yaw_tf: Transform = ((float(q[0]), float(q[1]), float(q[2])), K.yaw_quat(float(q[3])))
        self.held_tf = compose(invert(yaw_tf), self._pose(name))

    # ------------------------------------------------------------- rendering
    def _render_rgb(self, width: int, height: int) -> np.ndarray:
        return render(self.client, self.camera, width, height)

    # ------------------------------------------------------ privileged access
    def save_state(self) -> Snapshot:
        """Snapshot the world (for oracles and tests); restore with :meth:`restore_state`."""
        sid = p.saveState(physicsClientId=self.client)
        return Snapshot(sid, self.held, self.held_tf, self.mode, dict(self.released),
                        self.steps, {k: list(v) for k, v in self.spilled.items()})

    def restore_state(self, snap: Snapshot) -> None:
        self._release()
        p.restoreState(stateId=snap.state_id, physicsClientId=self.client)
        self.mode, self.tilt = snap.mode, 0.0
        self.released = dict(snap.released)
        self.spilled = {kind: list(snap.spilled.get(kind, [])) for kind in self.beads}
        if snap.held is not None:
            # the grasp constraint is not part of PyBullet's saved state: rebuild it
            self._attach(snap.held)
            self.held_tf = snap.held_tf
        q = self.gripper_pose()
        self._drive_to(q)
        self.steps = snap.steps
        self._version += 1

    def info_extra(self) -> dict[str, Any]:
        return {"held": self.held, "mode": self.mode, "spilled": self.spilled_counts()}

    def exploration_cell(self) -> tuple[int, ...]:
        """(drawer opening in 0.08 steps, hand: empty / top grasp / side grasp, where the
        mug stands: elsewhere or toppled / in the drawer / on one of the place surfaces,
        tea in the mug 0 / 1-2 / 3+, beans in the mug 0 / 1-4 / 5+, beans in the hopper
        0 / 1-4 / 5+, coffee in the mug 0 / 1-2 / 3+)."""
        hand = 0 if self.held is None else (2 if self.mode == "side" else 1)
        pos, orn = self._pose("mug")
        where = 0
        if self.held is None and K.upright(orn):
            drawer = self._pose("drawer")[0]
            spots = [drawer[:2]] + [centre for centre, _ in S.SURFACES.values()]
            for i, (x, y) in enumerate(spots):
                if max(abs(pos[0] - x), abs(pos[1] - y)) < 0.06:
                    where = i + 1
                    break
        counts = self.bead_counts()
        mug, hopper = counts["mug"], counts["coffee_machine"]
        return (min(int(self.drawer_opening() / 0.08), 3), hand, where,
                _bucket(mug["tea"], 3), _bucket(mug["bean"], MIN_BEANS),
                _bucket(hopper["bean"], MIN_BEANS), _bucket(mug["coffee"], 3))


def _bucket(count: int, enough: int) -> int:
    """0 for none, 1 for some, 2 for at least ``enough``."""
    return 0 if count <= 0 else (1 if count < enough else 2)
