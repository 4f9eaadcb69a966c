"""Geometry and physical constants of the Kitchen scene (``domains.md`` restated as code).

World frame: the table top is the plane z = 0; the camera looks from +x. Every body is a
compound of boxes (beads are spheres). Layout, top view:

* cabinet at (-0.3, 0.3), front face at x = -0.15; its drawer (a prismatic joint along +x,
  travel 0.25) holds the mug; the handle bar sits 0.07 in front of the drawer's face;
* re-grasp platform at (0.15, 0.05);
* tea dispenser: pad at (0.0, -0.35), column behind it (-x), an arm with the tap's nozzle
  over the pad;
* bean dispenser: the same shape over the grinder (a taller pad) at (0.3, -0.18);
* coffee machine: a tower at (-0.4, 0.0) with an open hopper on top (rim at z = 0.36) and
  its own spout and pad in front at (-0.2, 0.0).

Departures from the reference values, and why:

* The mug is a square cup (boxes only), 0.07 wide, 0.08 tall, 0.06 inside. Beads are 0.015
  across (all three kinds), 10 per dispenser.
* Grasp distance: the gap between the palm and the mug (its rim for a top grasp, its near
  wall for a side grasp) in [0.005, 0.025], instead of [0.03, 0.05] measured from a point of
  the reference mesh; the 0.045-long fingers overlap the mug by 0.02 to 0.04.
* open(drawer): the grasp point is an offset from the handle's centre (not a world point)
  and the pull a distance along the drawer's opening direction (+x) in [0, 0.4]; pulls past
  the joint's remaining travel are infeasible.
* pour: the mug is held 0.1 above the hopper's rim (z about 0.46, "about 0.5" in the
  reference), higher lets beads bounce out.
"""

from __future__ import annotations

from daf.sim.bodies import BodySpec, BoxPart
from daf.skills.tool_use_scene import FINGER_GAP_HALF, FINGER_LEN, GRASP_REGION, GRIPPER

__all__ = ["FINGER_GAP_HALF", "FINGER_LEN", "GRASP_REGION", "GRIPPER"]

TABLE = BodySpec(
    "table", (BoxPart((0.6, 0.6, 0.025), (-0.05, 0.0, -0.025)),), mass=0.0,
    rgba=(0.82, 0.72, 0.58, 1.0), friction=0.6,
)

# ---------------------------------------------------------------- cabinet and drawer
CAB_POS = (-0.3, 0.3, 0.0)
CABINET = BodySpec(
    "cabinet",
    (
        BoxPart((0.15, 0.085, 0.01), (0.0, 0.0, 0.01)),  # floor
        BoxPart((0.15, 0.085, 0.01), (0.0, 0.0, 0.14)),  # top
        BoxPart((0.01, 0.085, 0.055), (-0.14, 0.0, 0.075)),  # back
        BoxPart((0.15, 0.01, 0.055), (0.0, 0.075, 0.075)),  # sides
        BoxPart((0.15, 0.01, 0.055), (0.0, -0.075, 0.075)),
    ),
    mass=0.0, rgba=(0.55, 0.38, 0.25, 1.0), friction=0.5,
)
TRAY_INNER = 0.06
"""Half inner size of the drawer's tray: 0.025 around the mug, too little for a side grasp."""
DRAWER = BodySpec(
    "drawer",
    (
        BoxPart((0.07, 0.07, 0.005), (0.0, 0.0, -0.005)),  # floor (top at the link origin)
        BoxPart((0.005, 0.07, 0.035), (-0.065, 0.0, 0.035)),  # back wall
        BoxPart((0.07, 0.005, 0.035), (0.0, 0.065, 0.035)),  # side walls
        BoxPart((0.07, 0.005, 0.035), (0.0, -0.065, 0.035)),
        BoxPart((0.005, 0.07, 0.052), (0.065, 0.0, 0.042)),  # front panel
        BoxPart((0.03, 0.005, 0.005), (0.1, 0.045, 0.06)),  # handle posts
        BoxPart((0.03, 0.005, 0.005), (0.1, -0.045, 0.06)),
        BoxPart((0.01, 0.05, 0.01), (0.14, 0.0, 0.06)),  # handle bar
    ),
    mass=1.0, rgba=(0.75, 0.55, 0.35, 1.0), friction=0.6,
)
DRAWER_OFFSET = (0.08, 0.0, 0.031)
"""Link frame (tray floor top, centre) from the cabinet's frame with the drawer closed."""
DRAWER_TRAVEL = 0.25
HANDLE = (0.14, 0.0, 0.06)
"""Handle bar centre in the drawer's frame."""
HANDLE_HALF = (0.01, 0.05, 0.01)

# ---------------------------------------------------------------------------- mug
MUG_HALF = 0.035
MUG_INNER = 0.03
MUG_HEIGHT = 0.08
MUG_FLOOR = 0.006
_wz = MUG_HEIGHT / 2
MUG = BodySpec(
    "mug",
    (
        BoxPart((MUG_HALF, MUG_HALF, MUG_FLOOR / 2), (0.0, 0.0, -_wz + MUG_FLOOR / 2)),
        BoxPart((0.0025, MUG_HALF, _wz), (MUG_INNER + 0.0025, 0.0, 0.0)),
        BoxPart((0.0025, MUG_HALF, _wz), (-MUG_INNER - 0.0025, 0.0, 0.0)),
        BoxPart((MUG_INNER, 0.0025, _wz), (0.0, MUG_INNER + 0.0025, 0.0)),
        BoxPart((MUG_INNER, 0.0025, _wz), (0.0, -MUG_INNER - 0.0025, 0.0)),
    ),
    mass=0.2, rgba=(0.9, 0.9, 0.95, 1.0), friction=0.8,
)
"""Origin at the cup's centre; open at +z."""

# ----------------------------------------------------------------------- surfaces
PLATFORM_CENTER = (0.15, 0.05)
PLATFORM_HALF = (0.05, 0.05, 0.02)
PLATFORM = BodySpec("platform", (BoxPart(PLATFORM_HALF, (0.0, 0.0, PLATFORM_HALF[2])),),
                    mass=0.0, rgba=(0.3, 0.6, 0.3, 1.0), friction=0.8)

NOZZLE_GAP = 0.02
"""Height of a tap's nozzle above the rim of a mug standing on its pad."""


def dispenser(name: str, pad_half_z: float, rgba: tuple[float, float, float, float],
              tower: tuple[BoxPart, ...] = ()) -> BodySpec:
    """A pad with a column behind it (-x) and an arm carrying a nozzle over the pad centre.

    The body's origin is the pad's centre on the table; ``tower`` replaces the column.
    """
    top = 2 * pad_half_z
    nozzle_bottom = top + MUG_HEIGHT + NOZZLE_GAP
    height = nozzle_bottom + 0.08
    column = tower or (BoxPart((0.03, 0.04, height / 2), (-0.11, 0.0, height / 2)),)
    return BodySpec(
        name,
        (
            BoxPart((0.05, 0.05, pad_half_z), (0.0, 0.0, pad_half_z)),
            *column,
            BoxPart((0.065, 0.03, 0.02), (-0.025, 0.0, nozzle_bottom + 0.04)),
            BoxPart((0.012, 0.012, 0.01), (0.0, 0.0, nozzle_bottom + 0.01)),
        ),
        mass=0.0, rgba=rgba, friction=0.8,
    )


TEA_CENTER = (0.0, -0.35)
TEA = dispenser("tea_dispenser", 0.01, (0.2, 0.5, 0.35, 1.0))
BEAN_CENTER = (0.3, -0.18)
BEAN = dispenser("bean_dispenser", 0.02, (0.35, 0.25, 0.2, 1.0))
"""Its pad is the grinder."""

MACHINE_CENTER = (-0.2, 0.0)
"""The coffee machine's pad (under its spout); the tower stands 0.2 behind it."""
HOPPER = (-0.2, 0.0, 0.3)
"""Hopper floor centre in the machine's frame: the tower's top."""
HOPPER_INNER = 0.06
HOPPER_RIM = 0.36
_hx = HOPPER[0]
MACHINE = dispenser(
    "coffee_machine", 0.01, (0.25, 0.25, 0.3, 1.0),
    tower=(
        BoxPart((0.1, 0.1, 0.15), (_hx, 0.0, 0.15)),
        BoxPart((0.005, 0.07, 0.03), (_hx + HOPPER_INNER + 0.005, 0.0, 0.33)),
        BoxPart((0.005, 0.07, 0.03), (_hx - HOPPER_INNER - 0.005, 0.0, 0.33)),
        BoxPart((0.06, 0.005, 0.03), (_hx, HOPPER_INNER + 0.005, 0.33)),
        BoxPart((0.06, 0.005, 0.03), (_hx, -HOPPER_INNER - 0.005, 0.33)),
    ),
)

SURFACES = {
    "platform": (PLATFORM_CENTER, 2 * PLATFORM_HALF[2]),
    "tea_tap": (TEA_CENTER, 0.02),
    "bean_tap": (BEAN_CENTER, 0.04),
    "machine_platform": (MACHINE_CENTER, 0.02),
}
"""Place surfaces: centre (x, y) and top height."""

# -------------------------------------------------------------------------- beads
BEAD_RADIUS = 0.0075
BEAD_MASS = 0.003
BEADS_PER_SOURCE = 10
BEAD_KINDS = ("coffee", "bean", "tea")
BEAD_RGBA = {"coffee": (0.25, 0.12, 0.05, 1.0), "bean": (0.55, 0.35, 0.1, 1.0),
             "tea": (0.3, 0.75, 0.2, 1.0)}
PARK = (5.0, 5.0, -2.0)
"""Where unreleased beads wait, resting apart on a hidden floor (the reservoirs)."""
PARK_FLOOR = BodySpec("park", (BoxPart((1.0, 1.0, 0.01), (0.0, 0.0, -0.01)),), mass=0.0)
FLOOR_Z = -0.75
"""The room's floor, 0.75 under the table top: what falls off the table comes to rest on it
(it has no visual shape, so frames are those of a scene without it)."""
FLOOR_HALF = (3.0, 3.0, 0.05)
SPILL_Z = -0.06
"""A released bead below this height (under the table's slab) has fallen off the table: it
is spilled, counted, and moved to a spill tray beside the reservoirs, out of the scene."""

# ------------------------------------------------------------------------ gripper
SAFE_Z = 0.5
"""Transit height above everything (the hopper rim is at 0.36)."""
STATIC = ("table", "cabinet", "platform", "tea_dispenser", "bean_dispenser", "coffee_machine")
