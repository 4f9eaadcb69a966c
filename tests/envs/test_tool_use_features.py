"""Object-relative features of the Tool-Use state (``features="relative"``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import daf
from daf.envs.tool_use import ToolUseEnv
from daf.envs.tool_use_features import RELATIVE_DIM, WORLD_DIM, relative_features, with_relative
from daf.skills.library import InvalidActionError
from daf.training.envs import obs_shape

GRASP = [0.1, 0.0, 0.045]  # on the long arm, in the tool's frame (metres)


def _random_states(rng: np.random.Generator, n: int) -> np.ndarray:
    """World-coordinate states with planar object yaws, as the env produces them."""
    s = np.zeros((n, WORLD_DIM))
    for i in (0, 7, 14):
        s[:, i:i + 3] = rng.uniform(-0.6, 0.6, (n, 3))
        yaw = rng.uniform(-math.pi, math.pi, n)
        s[:, i + 5], s[:, i + 6] = np.sin(yaw / 2), np.cos(yaw / 2)
    s[:, 21:24] = rng.uniform(-0.6, 0.6, (n, 3))
    g = rng.uniform(-math.pi, math.pi, n)
    s[:, 24], s[:, 25] = np.sin(g), np.cos(g)
    s[np.arange(n), 26 + rng.integers(0, 4, n)] = 1.0
    return s


def _move_scene(s: np.ndarray, yaw: float, shift: tuple[float, float]) -> np.ndarray:
    """Rotate every pose by ``yaw`` about the origin and shift it in the plane."""
    out = s.copy()
    c, si = math.cos(yaw), math.sin(yaw)
    for i in (0, 7, 14, 21):
        x, y = s[:, i].copy(), s[:, i + 1].copy()
        out[:, i], out[:, i + 1] = c * x - si * y + shift[0], si * x + c * y + shift[1]
    for i in (0, 7, 14):
        half = np.arctan2(s[:, i + 5], s[:, i + 6]) + yaw / 2
        out[:, i + 5], out[:, i + 6] = np.sin(half), np.cos(half)
    g = np.arctan2(s[:, 24], s[:, 25]) + yaw
    out[:, 24], out[:, 25] = np.sin(g), np.cos(g)
    return out


def test_relations_between_objects_do_not_change_when_the_whole_scene_moves() -> None:
    s = _random_states(np.random.default_rng(0), 50)
    moved = _move_scene(s, 1.1, (0.3, -0.2))
    a, b = relative_features(s), relative_features(moved)
    # gripper, tool and cube frames (the first 31 floats) move with the scene ...
    np.testing.assert_allclose(a[:, :31], b[:, :31], atol=1e-5)
    # ... the target's offsets do not (the target stayed where it was)
    assert np.abs(a[:, 31:] - b[:, 31:]).max() > 0.1


def test_relative_features_check_their_input() -> None:
    with pytest.raises(ValueError, match="30 floats"):
        relative_features(np.zeros(29))
    assert with_relative(np.zeros((4, 7, WORLD_DIM))).shape == (4, 7, WORLD_DIM + RELATIVE_DIM)


def test_env_appends_the_features_to_the_world_state() -> None:
    world, rel = ToolUseEnv(task="blue"), ToolUseEnv(task="blue", features="relative")
    assert obs_shape(rel) == (WORLD_DIM + RELATIVE_DIM,)
    for env in (world, rel):
        env.reset(seed=3)
    for name, native in (("grasp(tool)", GRASP), ("poke(cube2)", [0.06, 0.0, 0.004, -0.35])):
        o_w = world.step(world.library.action(name, native))[0]["state"]
        o_r = rel.step(rel.library.action(name, native))[0]["state"]
        np.testing.assert_allclose(o_r[:WORLD_DIM], o_w, atol=1e-6)
        np.testing.assert_allclose(o_r[WORLD_DIM:], relative_features(o_w), atol=1e-6)
    world.close()
    rel.close()


def test_a_held_tool_is_seen_where_it_was_grasped() -> None:
    """After grasp(tool) at (x, y) in the tool's frame the gripper sits at (x, y) in it."""
    env = ToolUseEnv(task="red", features="relative")
    for seed in range(3):
        env.reset(seed=seed)
        obs, _, _, _, info = env.step(env.library.action("grasp(tool)", GRASP))
        assert info["held"] == "tool"
        f = obs["state"][WORLD_DIM:]
        gripper_in_tool = f[21:24]  # after cube1 and cube2 in the tool's frame
        np.testing.assert_allclose(gripper_in_tool[:2], GRASP[:2], atol=0.01)
    env.close()


def test_bad_feature_options_are_one_line_errors() -> None:
    with pytest.raises(InvalidActionError, match="unknown features 'polar'; allowed: world, "
                                                 "relative"):
        ToolUseEnv(task="red", features="polar")
    with pytest.raises(InvalidActionError, match="use obs='state'"):
        ToolUseEnv(task="red", obs="image", features="relative")


def test_check_env_passes_with_relative_features() -> None:
    env = daf.make("tool-use", task="stack", features="relative")
    check_env(env, skip_render_check=True)
    env.close()
