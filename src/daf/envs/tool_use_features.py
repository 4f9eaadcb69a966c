"""Object-relative features of the Tool-Use state (beyond the paper).

The 30-float state gives every pose in world coordinates. Whether a skill is afforded
depends mostly on where things are relative to each other: where the hook is held in the
gripper, where the cubes are relative to the hook and to the target. After the hook stroke
of the stack task the tool lies somewhere new and red sits on the target, so states the
learner has seen blue's skills in and states where stack needs them are far apart in world
coordinates although the relations that decide poke and grasp are the same
(``scripts/probe_blue_belief_after_red.py``). ``ToolUseEnv(features="relative")`` appends
the features below to the state; they are a fixed function of the 30 floats, so
:func:`relative_features` can also convert recorded states.

Frames are planar (position, yaw): the gripper's, the tool's, cube1's and the target's
(axis-aligned, at the target's centre). Appended, in this order (43 floats):

* tool, cube1 and cube2 in the gripper's frame: position (3) and (sin, cos) of the yaw
  relative to the gripper's (2), 15 floats;
* cube1, cube2 and the gripper in the tool's frame: position (3 each), and (sin, cos) of
  each cube's yaw relative to the tool's (2 each), 13 floats;
* cube2 in cube1's frame: position, 3 floats;
* tool, cube1, cube2 and the gripper relative to the target's centre: position, 12 floats.
"""

from __future__ import annotations

import numpy as np

from daf.skills import tool_use_scene as S

WORLD_DIM = 30
"""Length of the world-coordinate state (see :mod:`daf.envs.tool_use`)."""
RELATIVE_DIM = 43
"""Number of floats :func:`relative_features` appends."""
FEATURES = ("world", "relative")
"""What ``ToolUseEnv(features=...)`` accepts."""

_OBJECTS = {"tool": 0, "cube1": 7, "cube2": 14}
_GRIPPER = 21
_TARGET = np.array([S.TARGET_CENTER[0], S.TARGET_CENTER[1], S.TARGET_HALF[2]])


def _yaw_of_quat(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _in_frame(pos: np.ndarray, origin: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    d = pos - origin
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1], d[..., 2]],
                    axis=-1)


def _rel_yaw(a: np.ndarray, frame: np.ndarray) -> np.ndarray:
    return np.stack([np.sin(a - frame), np.cos(a - frame)], axis=-1)


def relative_features(state: np.ndarray) -> np.ndarray:
    """The 43 object-relative floats of world-coordinate states ``(..., 30)``, float32."""
    state = np.asarray(state, dtype=np.float64)
    if state.shape[-1] != WORLD_DIM:
        raise ValueError(f"expected Tool-Use states of {WORLD_DIM} floats, got shape "
                         f"{state.shape}")
    pos = {n: state[..., i:i + 3] for n, i in _OBJECTS.items()}
    yaw = {n: _yaw_of_quat(state[..., i + 3:i + 7]) for n, i in _OBJECTS.items()}
    g_pos = state[..., _GRIPPER:_GRIPPER + 3]
    g_yaw = np.arctan2(state[..., _GRIPPER + 3], state[..., _GRIPPER + 4])
    parts: list[np.ndarray] = []
    for n in _OBJECTS:
        parts += [_in_frame(pos[n], g_pos, g_yaw), _rel_yaw(yaw[n], g_yaw)]
    for n in ("cube1", "cube2"):
        parts.append(_in_frame(pos[n], pos["tool"], yaw["tool"]))
    parts.append(_in_frame(g_pos, pos["tool"], yaw["tool"]))
    for n in ("cube1", "cube2"):
        parts.append(_rel_yaw(yaw[n], yaw["tool"]))
    parts.append(_in_frame(pos["cube2"], pos["cube1"], yaw["cube1"]))
    for p in (pos["tool"], pos["cube1"], pos["cube2"], g_pos):
        parts.append(p - _TARGET)
    out = np.concatenate(parts, axis=-1).astype(np.float32)
    assert out.shape[-1] == RELATIVE_DIM
    return out


def with_relative(state: np.ndarray) -> np.ndarray:
    """World-coordinate states ``(..., 30)`` with their relative features appended."""
    state = np.asarray(state, dtype=np.float32)
    return np.concatenate([state, relative_features(state)], axis=-1)
