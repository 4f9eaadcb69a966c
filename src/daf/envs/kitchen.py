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
hopper. Released beads never return to a reservoir.

State observation (28 floats): the mug's position (3) and quaternion xyzw with w >= 0 (4);
the drawer's opening (1); the gripper's position (3), (sin, cos) of its yaw (2) and wrist
mode (1: side); a one-hot of what is held (nothing, mug); and for each of mug, coffee
machine, tea dispenser, bean dispenser the number of coffee, bean and tea beads it contains
(12; a dispenser contains its unreleased beads, the machine its hopper and its unreleased
coffee). Image observation: RGB from a fixed camera, one of :data:`CAMERAS` (the
``camera`` argument). ``bead_view_scale`` s (beyond the paper, default 1) draws every bead
as a sphere of s times its radius in the frames; the physics, the counts and the features
are those of the real beads (radius 0.0075, the reference's 0.015 diameter), so only what
a camera sees changes. At s = 1 the facts the get-coffee chain turns on take a handful of
the 16384 pixels of a 128 x 128 frame from the high camera: beans in the mug 7 in the
median, in the hopper 7, coffee in the mug 3.5 (``scripts/kitchen_bead_pixels.py``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import pybullet as p

from daf.envs.physical import PhysicalSkillEnv
from daf.sim.articulated import build_prismatic_body, build_sphere
from daf.sim.bodies import BodySpec, build_body
from daf.sim.camera import Camera, render
from daf.sim.gripper import DrivenGripper
from daf.sim.motion import MotionConfig, MotionPlanner
from daf.sim.transforms import Transform, compose, invert, quat_yaw
from daf.skills import kitchen as K
from daf.skills import kitchen_scene as S
from daf.skills.library import InvalidActionError, SkillLibrary, SkillSpec
from daf.skills.motions import Move, Release, Settle

DT = 1.0 / 240.0
HOME = np.array([0.3, 0.0, S.SAFE_Z, 0.0])
PLACED: dict[str, tuple[BodySpec, tuple[float, float, float]]] = {
    "table": (S.TABLE, (0.0, 0.0, 0.0)),
    "platform": (S.PLATFORM, (*S.PLATFORM_CENTER, 0.0)),
    "tea_dispenser": (S.TEA, (*S.TEA_CENTER, 0.0)),
    "bean_dispenser": (S.BEAN, (*S.BEAN_CENTER, 0.0)),
    "coffee_machine": (S.MACHINE, (*S.MACHINE_CENTER, 0.0)),
}
"""The static bodies: spec and base position."""
CAMERAS: dict[str, Camera] = {
    "front": Camera(eye=(0.9, 0.0, 0.95), target=(-0.1, 0.0, 0.1), fov=60.0),
    "high": Camera(eye=(0.8, 0.0, 1.45), target=(-0.1, 0.0, 0.15), fov=45.0),
}
"""The fixed cameras an image observation may come from. "front" (the default, and the
camera of every pixel run committed before cameras had names) looks from low over the
table's front edge; "high" looks down more steeply (about 55 degrees) and from nearer, so
the objects fill more of the frame and the beads in the mug are seen from above, with the
drawer, the taps and the mug held above the machine for a pour all inside it. In 128 x 128
frames of the scripted get-coffee chain of the tests (seed 0) the beads cover 4, 8, 2 and 2
pixels with "front" and 5, 20, 9 and 14 with "high" (beans in the mug under the tap, the
mug re-grasped, beans poured into the machine, coffee in the mug on its platform;
``tests/envs/test_kitchen.py::test_high_camera_shows_more_of_the_beads``)."""
CAMERA = CAMERAS["front"]
MAX_BEAD_VIEW_SCALE = 3.0
"""The largest ``bead_view_scale``: beads drawn at most 3 times their radius (0.0225, a
little under the mug's inner half-width of 0.03)."""
MOTION = MotionConfig(low=(-0.55, -0.55, 0.0), high=(0.5, 0.55, 0.65), transit_z=S.SAFE_Z)
COUNTED = ("mug", "coffee_machine", "tea_dispenser", "bean_dispenser")
POSE_FEATURES = 16
"""Pose and gripper numbers at the start of the features, before the bead counts."""
STATE_DIM = POSE_FEATURES + len(COUNTED) * len(S.BEAD_KINDS)


def count_column(obj: str, kind: str) -> int:
    """Index in the features (``obs="state"``, ``state_vector()``) of the number of ``kind``
    beads (``kitchen_scene.BEAD_KINDS``) that ``obj`` (one of :data:`COUNTED`) contains."""
    return POSE_FEATURES + len(S.BEAD_KINDS) * COUNTED.index(obj) + S.BEAD_KINDS.index(kind)


MUG_POSITION, MUG_QUATERNION = slice(0, 3), slice(3, 7)
"""Columns of the features holding the mug's position and quaternion (xyzw, w >= 0)."""
SIDE_MODE, HOLDS_MUG = 13, 15
"""Columns of the features: the wrist mode (1: side) and "the mug is held" (1)."""

TAPS = {"tea": (S.TEA_CENTER, 0.02), "bean": (S.BEAN_CENTER, 0.04),
        "coffee": (S.MACHINE_CENTER, 0.02)}
"""Each source's tap: pad centre (x, y) and pad top."""


def mug_under_tap(
    pos: Sequence[float] | np.ndarray, orn: Sequence[float] | np.ndarray, kind: str
) -> bool:
    """Whether a mug standing free at ``pos``, ``orn`` is where ``kind``'s tap releases into
    it: upright on the tap's pad, the nozzle at least 0.01 inside its inner walls."""
    (tx, ty), top = TAPS[kind]
    pos3 = (float(pos[0]), float(pos[1]), float(pos[2]))
    quat = (float(orn[0]), float(orn[1]), float(orn[2]), float(orn[3]))
    if not K.upright(quat) or abs(pos3[2] - S.MUG_HEIGHT / 2 - top) > 0.01:
        return False
    local = compose(invert((pos3, quat)), ((tx, ty, pos3[2]), (0.0, 0.0, 0.0, 1.0)))[0]
    return max(abs(local[0]), abs(local[1])) < S.MUG_INNER - 0.01


MIN_BEANS = 5


@dataclass
class Snapshot:
    """A saved world state (privileged access for oracles)."""

    state_id: int
    held: str | None
    held_tf: Transform | None
    mode: str
    released: dict[str, int] = field(default_factory=dict)
    steps: int = 0


class KitchenEnv(PhysicalSkillEnv):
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
        self.gripper = build_body(c, S.GRIPPER, tuple(HOME[:3]))  # type: ignore[arg-type]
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

    def bead_counts(self) -> dict[str, dict[str, int]]:
        """How many beads of each kind every counted object contains."""
        out = {name: {kind: 0 for kind in S.BEAD_KINDS} for name in COUNTED}
        out["tea_dispenser"]["tea"] = S.BEADS_PER_SOURCE - self.released["tea"]
        out["bean_dispenser"]["bean"] = S.BEADS_PER_SOURCE - self.released["bean"]
        out["coffee_machine"]["coffee"] = S.BEADS_PER_SOURCE - self.released["coffee"]
        for name, kinds in self.beads_inside().items():
            for kind, ids in kinds.items():
                out[name][kind] += len(ids)
        return out

    def beads_inside(self) -> dict[str, dict[str, list[int]]]:
        """The body ids of the released beads of each kind that the mug and the coffee
        machine's hopper hold (keys ``"mug"`` and ``"coffee_machine"``)."""
        out: dict[str, dict[str, list[int]]] = {
            name: {kind: [] for kind in S.BEAD_KINDS} for name in ("mug", "coffee_machine")}
        mug_inv = invert(self._pose("mug"))
        hx, hy = K.hopper_center()
        c = self.client
        for kind, ids in self.beads.items():
            for b in ids[: self.released[kind]]:
                pos = p.getBasePositionAndOrientation(b, physicsClientId=c)[0]
                local = compose(mug_inv, (pos, (0.0, 0.0, 0.0, 1.0)))[0]
                if (max(abs(local[0]), abs(local[1])) < S.MUG_INNER
                        and -S.MUG_HEIGHT / 2 < local[2] < S.MUG_HEIGHT / 2 + 0.005):
                    out["mug"][kind].append(b)
                elif (max(abs(pos[0] - hx), abs(pos[1] - hy)) < S.HOPPER_INNER
                      and S.HOPPER[2] < pos[2] < S.HOPPER_RIM + 0.01):
                    out["coffee_machine"][kind].append(b)
        return out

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

    # --------------------------------------------------------------- beads
    def _under_tap(self, kind: str) -> bool:
        return self.held != "mug" and mug_under_tap(*self._pose("mug"), kind)

    def _dispense(self) -> None:
        for kind in ("tea", "bean", "coffee"):
            if self.released[kind] >= S.BEADS_PER_SOURCE or not self._under_tap(kind):
                continue
            if kind == "coffee" and self.bead_counts()["coffee_machine"]["bean"] < MIN_BEANS:
                continue
            (tx, ty), top = TAPS[kind]
            z = top + S.MUG_HEIGHT + S.NOZZLE_GAP - S.BEAD_RADIUS - 0.002
            for i in range(self.released[kind], S.BEADS_PER_SOURCE):
                r, a = 0.004 * ((i % 3) / 2), 2.4 * i
                b = self.beads[kind][i]
                p.resetBasePositionAndOrientation(
                    b, (tx + r * math.cos(a), ty + r * math.sin(a), z), (0, 0, 0, 1),
                    physicsClientId=self.client)
                p.resetBaseVelocity(b, (0, 0, -0.3), (0, 0, 0), physicsClientId=self.client)
                self.released[kind] = i + 1
                self._step_physics(12)
            self._step_physics(90)

    # ------------------------------------------------------------- rendering
    def _render_rgb(self, width: int, height: int) -> np.ndarray:
        return render(self.client, self.camera, width, height)

    # ------------------------------------------------------ privileged access
    def save_state(self) -> Snapshot:
        """Snapshot the world (for oracles and tests); restore with :meth:`restore_state`."""
        sid = p.saveState(physicsClientId=self.client)
        return Snapshot(sid, self.held, self.held_tf, self.mode, dict(self.released),
                        self.steps)

    def restore_state(self, snap: Snapshot) -> None:
        self._release()
        p.restoreState(stateId=snap.state_id, physicsClientId=self.client)
        self.mode, self.tilt = snap.mode, 0.0
        self.released = dict(snap.released)
        if snap.held is not None:
            # the grasp constraint is not part of PyBullet's saved state: rebuild it
            self._attach(snap.held)
            self.held_tf = snap.held_tf
        q = self.gripper_pose()
        self._drive_to(q)
        self.steps = snap.steps
        self._version += 1

    def info_extra(self) -> dict[str, Any]:
        return {"held": self.held, "mode": self.mode}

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
