"""The Kitchen env's constants and geometry helpers: the physics step, cameras, motion limits,
the layout of the state vector, the taps and what counts as at rest."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from daf.sim.bodies import BodySpec
from daf.sim.camera import Camera
from daf.sim.motion import MotionConfig
from daf.sim.transforms import compose, invert
from daf.skills import kitchen as K
from daf.skills import kitchen_scene as S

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
REST_SPEED, REST_SPIN = 0.005, 0.05
"""The mug (and the drawer) count as at rest below these speeds (m/s, rad/s); a mug standing
or lying still moves under 1e-4 m/s and 3e-3 rad/s."""
MAX_SETTLE_STEPS = 480
"""At most 2 s of physics for the world to come to rest after a skill."""
