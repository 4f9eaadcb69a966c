"""What a feasible skill does, as a list of gripper motions the simulator executes.

A skill's feasibility check produces this plan (collision-checked, in the collision world);
execution replays it physically: the gripper follows the waypoints, closes, releases.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Move:
    """Follow waypoints q = (x, y, z, yaw) at ``speed`` m/s."""

    waypoints: tuple[np.ndarray, ...]
    speed: float = 0.8


@dataclass(frozen=True)
class Close:
    """Close the fingers; whatever overlaps the space between them is attached."""


@dataclass(frozen=True)
class Release:
    """Open the fingers and let go of the held object."""


@dataclass(frozen=True)
class Settle:
    """Let the physics run for a number of steps with the gripper still."""

    steps: int = 30


Motion = Move | Close | Release | Settle
