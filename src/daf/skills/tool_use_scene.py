"""Geometry and physical constants of the Tool-Use scene (``domains.md`` restated as code).

World frame: the table top is the plane z = 0, x points away from the virtual wall toward the
robot's side. Departures from the reference values, and why:

* The pipe is 0.09 wide (inner 0.07) instead of 0.08 (inner 0.06): with 0.06 inside, the
  0.06-wide blue cube touches both walls and friction decides the outcome, not the skill.
  It is a closed tube (floor, two walls, roof) open at both ends, so the gripper cannot
  reach into it from above.
* The hook's short arm points toward -y from the -x end of the long arm. Skill parameters of
  hook and poke are expressed for this shape (see :mod:`daf.skills.tool_use`).
"""

from __future__ import annotations

from daf.sim.bodies import BodySpec, BoxPart, box

WALL_X = -0.4
"""The virtual wall: the gripper's end-effector never has x < WALL_X."""

TABLE = BodySpec(
    "table", (BoxPart((1.0, 0.8, 0.025), (0.1, 0.0, -0.025)),), mass=0.0,
    rgba=(0.82, 0.72, 0.58, 1.0), friction=0.5,
)

BAR = 0.0125  # half thickness of the hook's square bars (0.025)
LONG_HALF = 0.25  # half length of the long arm (0.5)
SHORT_LEN = 0.2  # the short arm reaches 0.2 beyond the long arm
SHORT_CENTER = (-LONG_HALF + BAR, -BAR - SHORT_LEN / 2, 0.0)
"""Centre of the short arm in the tool frame (origin at the long arm's centre)."""
TIP = (LONG_HALF, 0.0, 0.0)
"""Free end of the long arm in the tool frame (the end that pokes)."""
TOOL = BodySpec(
    "tool",
    (
        BoxPart((LONG_HALF, BAR, BAR)),
        BoxPart((BAR, SHORT_LEN / 2, BAR), SHORT_CENTER),
    ),
    mass=1.0, rgba=(0.25, 0.25, 0.3, 1.0), friction=0.5,
)
TOOL_START = (0.2, 0.3)

CUBE1_HALF = (0.025, 0.025, 0.025)
CUBE1 = box("cube1", CUBE1_HALF, mass=0.5, rgba=(0.85, 0.15, 0.15, 1.0), friction=0.2)
CUBE1_X = (-0.6, -0.45)
CUBE1_Y = (0.1, 0.3)

PIPE_CENTER = (0.2, -0.3)
PIPE_HALF_LEN = 0.15
PIPE_INNER_HALF_W = 0.035
PIPE_WALL = 0.01
PIPE_HEIGHT = 0.1
_w = PIPE_INNER_HALF_W + PIPE_WALL
PIPE = BodySpec(
    "pipe",
    (
        BoxPart((PIPE_HALF_LEN, _w, PIPE_WALL / 2), (0.0, 0.0, PIPE_WALL / 2)),
        BoxPart((PIPE_HALF_LEN, PIPE_WALL / 2, PIPE_HEIGHT / 2),
                (0.0, PIPE_INNER_HALF_W + PIPE_WALL / 2, PIPE_HEIGHT / 2)),
        BoxPart((PIPE_HALF_LEN, PIPE_WALL / 2, PIPE_HEIGHT / 2),
                (0.0, -PIPE_INNER_HALF_W - PIPE_WALL / 2, PIPE_HEIGHT / 2)),
        BoxPart((PIPE_HALF_LEN, _w, PIPE_WALL / 2), (0.0, 0.0, PIPE_HEIGHT - PIPE_WALL / 2)),
    ),
    mass=0.0, rgba=(0.55, 0.6, 0.65, 1.0), friction=0.3,
)

CUBE2_HALF = (0.03, 0.03, 0.02)
CUBE2 = box("cube2", CUBE2_HALF, mass=1.0, rgba=(0.15, 0.3, 0.85, 1.0), friction=0.5)
CUBE2_X = (0.1, 0.15)
CUBE2_Y = -0.3

TARGET_CENTER = (0.4, 0.0)
TARGET_HALF = (0.05, 0.05, 0.01)
TARGET = box("target", TARGET_HALF, mass=0.0, rgba=(0.2, 0.75, 0.25, 1.0), friction=0.6)

WALL_MARKER = BodySpec(
    "wall", (BoxPart((0.004, 0.8, 0.0005)),), mass=0.0, rgba=(0.9, 0.2, 0.2, 1.0), collide=False
)
"""Drawn as a red line on the table (the CPU renderer has no transparency); no collision."""

# The gripper: origin at the palm's underside; fingers hang 0.045 below it and open along
# the gripper's local y with an inner gap of 0.08.
FINGER_LEN = 0.045
FINGER_GAP_HALF = 0.04
GRIPPER = BodySpec(
    "gripper",
    (
        BoxPart((0.012, 0.055, 0.012), (0.0, 0.0, 0.012)),
        BoxPart((0.01, 0.005, FINGER_LEN / 2), (0.0, FINGER_GAP_HALF + 0.005, -FINGER_LEN / 2)),
        BoxPart((0.01, 0.005, FINGER_LEN / 2), (0.0, -FINGER_GAP_HALF - 0.005, -FINGER_LEN / 2)),
    ),
    mass=3.0, rgba=(0.9, 0.9, 0.9, 1.0), friction=1.0,
)
"""Heavy enough (with gravity compensation, as an arm's controller would give) that a
1 kg tool held 0.2 from its centre sags under a millimetre."""
GRASP_REGION = BodySpec(
    "grasp_region",
    (BoxPart((0.01, FINGER_GAP_HALF, FINGER_LEN / 2), (0.0, 0.0, -FINGER_LEN / 2)),),
    mass=0.0, rgba=(0.0, 0.0, 0.0, 0.0),
)
"""The space between the fingers: an object overlapping it is what a closing grasp holds."""

MOVABLE = ("tool", "cube1", "cube2")
STATIC = ("table", "pipe", "target")
SAFE_Z = 0.22
"""Gripper height for transit above the scene."""
TOOL_CARRY_CLEARANCE = 0.004
"""How far above the table the tool's bars are held during hook and poke strokes."""
