"""The Tool-Use domain is real: feasibility comes from walls, collisions and motion plans,
and outcomes come from the physics."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pybullet as p
import pytest
from gymnasium.utils.env_checker import check_env

import daf
from daf.envs.base import SkillEnv
from daf.envs.tool_use import ToolUseEnv
from daf.skills import tool_use_scene as S
from daf.skills.library import InvalidActionError

GOOD_HOOK_GRASP = [0.1, 0.0, 0.045]
GOOD_POKE_GRASP = [-0.2, 0.0, 0.045]


def act(env: SkillEnv, name: str, native: list[float] | None = None) -> dict:
    return env.library.action(name, native)


def place_body(env: ToolUseEnv, name: str, xyz: tuple[float, float, float]) -> None:
    p.resetBasePositionAndOrientation(env.ids[name], xyz, (0, 0, 0, 1),
                                      physicsClientId=env.client)
    env._version += 1


def test_red_cube_beyond_the_wall_cannot_be_grasped(tool_env: ToolUseEnv) -> None:
    for seed in range(3):
        tool_env.reset(seed=seed)
        assert tool_env.poses()["cube1"][0][0] < S.WALL_X
        for x in (-0.03, 0.0, 0.03):
            for z in (0.03, 0.05):
                assert not tool_env.is_feasible(act(tool_env, "grasp(cube1)", [x, 0.0, z]))


def test_blue_cube_in_the_pipe_cannot_be_grasped(tool_env: ToolUseEnv) -> None:
    tool_env.reset(seed=0)
    for x in (-0.03, 0.0, 0.03):
        for y in (-0.03, 0.0, 0.03):
            assert not tool_env.is_feasible(act(tool_env, "grasp(cube2)", [x, y, 0.04]))
    # the same grasp is feasible once the cube lies in the open
    place_body(tool_env, "cube2", (0.0, -0.1, S.CUBE2_HALF[2]))
    assert tool_env.is_feasible(act(tool_env, "grasp(cube2)", [0.0, 0.0, 0.04]))


def test_grasp_inside_the_table_is_infeasible(tool_env: ToolUseEnv) -> None:
    tool_env.reset(seed=0)
    # z = 0.03 above the tool's centre puts the fingertips 2.5 mm into the table
    assert not tool_env.is_feasible(act(tool_env, "grasp(tool)", [0.1, 0.0, 0.03]))
    assert tool_env.is_feasible(act(tool_env, "grasp(tool)", [0.1, 0.0, 0.045]))


def test_grasp_in_empty_air_is_feasible_and_holds_nothing(tool_env: ToolUseEnv) -> None:
    tool_env.reset(seed=0)
    before = tool_env.poses()
    _, _, _, _, info = tool_env.step(act(tool_env, "grasp(tool)", [0.1, -0.15, 0.04]))
    assert info["feasible"]
    assert tool_env.held is None and info["held"] is None
    after = tool_env.poses()
    for name in S.MOVABLE:
        assert np.allclose(before[name][0], after[name][0], atol=1e-3)


@pytest.mark.parametrize("skill", ["place(target)", "place(cube1)", "hook(cube1)",
                                   "hook(cube2)", "poke(cube1)", "poke(cube2)"])
def test_skills_needing_a_held_object_are_infeasible_with_an_empty_hand(
    tool_env: ToolUseEnv, skill: str
) -> None:
    tool_env.reset(seed=0)
    rng = np.random.default_rng(0)
    i = tool_env.library.index(skill)
    for _ in range(5):
        params = rng.uniform(-1, 1, tool_env.library.max_params).astype(np.float32)
        assert not tool_env.is_feasible({"skill": i, "params": params})


def test_grasp_needs_an_empty_hand(tool_env: ToolUseEnv) -> None:
    tool_env.reset(seed=0)
    tool_env.step(act(tool_env, "grasp(tool)", GOOD_HOOK_GRASP))
    assert tool_env.held == "tool"
    place_body(tool_env, "cube2", (0.3, -0.1, S.CUBE2_HALF[2]))
    assert not tool_env.is_feasible(act(tool_env, "grasp(cube2)", [0.0, 0.0, 0.04]))


def test_goal_skills_are_afforded_exactly_in_their_goal_sets(tool_env: ToolUseEnv) -> None:
    tool_env.reset(seed=0)
    lib = tool_env.library
    zero = np.zeros(lib.max_params, np.float32)

    def afforded() -> set[str]:
        return {s.name for i, s in enumerate(lib.skills)
                if s.is_goal and tool_env.is_feasible({"skill": i, "params": zero})}

    assert afforded() == set()
    top = 2 * S.TARGET_HALF[2]
    tx, ty = S.TARGET_CENTER
    place_body(tool_env, "cube1", (tx + 0.02, ty - 0.01, top + S.CUBE1_HALF[2]))
    assert afforded() == {"on_target(cube1)"}
    place_body(tool_env, "cube2", (tx + 0.02, ty - 0.01, top + 2 * S.CUBE1_HALF[2]
                                   + S.CUBE2_HALF[2]))
    assert afforded() == {"on_target(cube1)", "on_cube1_on_target(cube2)"}
    place_body(tool_env, "cube1", (tx + 0.1, ty, S.CUBE1_HALF[2]))  # next to the pad
    place_body(tool_env, "cube2", (tx, ty, top + S.CUBE2_HALF[2]))
    assert afforded() == {"on_target(cube2)"}
    assert tool_env.goal_reached("blue") and not tool_env.goal_reached("red")


def test_hook_drags_the_red_cube_across_the_wall(tool_env: ToolUseEnv) -> None:
    for seed in range(2):
        tool_env.reset(seed=seed)
        _, _, _, _, info = tool_env.step(act(tool_env, "grasp(tool)", GOOD_HOOK_GRASP))
        assert info["feasible"] and tool_env.held == "tool" and info["held"] == "tool"
        x0 = tool_env.poses()["cube1"][0][0]
        _, _, _, _, info = tool_env.step(act(tool_env, "hook(cube1)", [-0.06, 0.0, 0.35, 0.0]))
        assert info["feasible"]
        x1 = tool_env.poses()["cube1"][0][0]
        assert x0 < S.WALL_X < x1
        assert tool_env.held is None  # the tool is let go at the end of the stroke
        assert tool_env.is_feasible(act(tool_env, "grasp(cube1)", [0.0, 0.0, 0.04]))


def test_hook_from_a_bad_tool_grasp_is_infeasible(tool_env: ToolUseEnv) -> None:
    """Held near the short arm, the gripper would have to cross the wall to hook."""
    tool_env.reset(seed=0)
    tool_env.step(act(tool_env, "grasp(tool)", [-0.2, 0.0, 0.045]))
    assert tool_env.held == "tool"
    assert tool_env.poses()["cube1"][0][0] < -0.55
    assert not tool_env.is_feasible(act(tool_env, "hook(cube1)", [-0.06, 0.0, 0.35, 0.0]))


def test_poke_pushes_the_blue_cube_out_of_the_pipe(tool_env: ToolUseEnv) -> None:
    tool_env.reset(seed=1, options={"task": "blue"})
    tool_env.step(act(tool_env, "grasp(tool)", GOOD_POKE_GRASP))
    assert tool_env.held == "tool"
    cx = tool_env.poses()["cube2"][0][0]
    dx = -0.03 - cx - 0.06
    _, _, _, _, info = tool_env.step(act(tool_env, "poke(cube2)", [0.06, 0.0, 0.004, dx]))
    assert info["feasible"]
    pipe_end = S.PIPE_CENTER[0] - S.PIPE_HALF_LEN
    assert tool_env.poses()["cube2"][0][0] < pipe_end - S.CUBE2_HALF[0] + 0.01
    assert tool_env.is_feasible(act(tool_env, "grasp(cube2)", [-0.01, 0.0, 0.04]))


def test_infeasible_attempt_changes_nothing_but_the_step_count(tool_env: ToolUseEnv) -> None:
    obs0, _ = tool_env.reset(seed=0)
    obs1, reward, term, trunc, info = tool_env.step(act(tool_env, "place(target)"))
    assert not info["feasible"] and reward == 0.0 and not term and not trunc
    assert np.array_equal(obs0["state"], obs1["state"])
    assert tool_env.steps == 1


def test_feasibility_queries_do_not_change_the_world() -> None:
    """Two envs, same seed and actions; one answers many queries in between."""
    a, b = daf.make("tool-use", task="red"), daf.make("tool-use", task="red")
    try:
        a.reset(seed=3)
        b.reset(seed=3)
        rng = np.random.default_rng(0)

        def query_many() -> None:
            answers = []
            for i in range(a.library.num_skills):
                for _ in range(4):
                    params = rng.uniform(-1, 1, 4).astype(np.float32)
                    answers.append(a.is_feasible({"skill": i, "params": params}))
            assert any(answers)  # some queries ran motion planning to the end

        for name, native in (("grasp(tool)", GOOD_HOOK_GRASP),
                             ("hook(cube1)", [-0.06, 0.0, 0.35, 0.0])):
            state = a._state().copy()
            query_many()
            assert np.array_equal(state, a._state())
            oa, *_ = a.step(act(a, name, native))
            ob, *_ = b.step(act(b, name, native))
            assert np.array_equal(oa["state"], ob["state"])
    finally:
        a.close()
        b.close()


def test_same_seed_and_actions_give_the_same_observations(
    state_trace: Callable[..., np.ndarray],
) -> None:
    """Also in an env that ran another episode before (every reset builds a fresh world)."""
    actions = [("grasp(tool)", GOOD_HOOK_GRASP), ("hook(cube1)", [-0.06, 0.02, 0.35, -0.05]),
               ("grasp(cube1)", [0.0, 0.0, 0.04]), ("place(target)", [0.01, 0.0])]
    runs = []
    for again in (False, True):
        env = daf.make("tool-use", task="red")
        assert isinstance(env, ToolUseEnv)
        runs.append(state_trace(env, 7, actions))
        if again:
            state_trace(env, 3, actions)
            runs.append(state_trace(env, 7, actions))
        env.close()
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])
    other = daf.make("tool-use", task="red")
    obs, _ = other.reset(seed=8)
    assert not np.array_equal(obs["state"], runs[0][0])
    other.close()


def test_reset_draws_initial_positions_from_the_stated_ranges(tool_env: ToolUseEnv) -> None:
    for seed in range(10):
        tool_env.reset(seed=seed)
        c1, c2, tool = (tool_env.poses()[n][0] for n in ("cube1", "cube2", "tool"))
        assert S.CUBE1_X[0] <= c1[0] <= S.CUBE1_X[1] and S.CUBE1_Y[0] <= c1[1] <= S.CUBE1_Y[1]
        assert S.CUBE2_X[0] <= c2[0] <= S.CUBE2_X[1] and abs(c2[1] - S.CUBE2_Y) < 1e-3
        assert np.hypot(tool[0] - S.TOOL_START[0], tool[1] - S.TOOL_START[1]) < 0.03


def test_tool_use_mixture_draws_red_and_blue() -> None:
    env = daf.make("tool-use", task="tool-use")
    tasks = {env.reset(seed=s)[1]["task"] for s in range(20)}
    assert tasks == {"red", "blue"}
    assert env.reset(seed=0, options={"task": "stack"})[1]["task"] == "stack"
    env.close()


def test_step_budget_truncates() -> None:
    env = daf.make("tool-use", task="red", step_budget=3)
    env.reset(seed=0)
    flags = [env.step(act(env, "place(target)"))[3] for _ in range(3)]
    assert flags == [False, False, True]
    env.close()


def test_check_env_passes() -> None:
    env = daf.make("tool-use", task="tool-use")
    check_env(env, skip_render_check=False)
    env.close()


def test_image_observations_and_render() -> None:
    env = daf.make("tool-use", task="red", obs="image", image_size=64)
    obs, _ = env.reset(seed=0)
    assert obs["image"].shape == (64, 64, 3) and obs["image"].dtype == np.uint8
    assert obs["image"].std() > 5  # a scene, not a blank frame
    assert env.observation_space.contains(obs)
    env.close()


@pytest.mark.parametrize(
    "action, message",
    [
        ({"skill": 99, "params": np.zeros(4, np.float32)}, "out of range"),
        ({"skill": 0, "params": np.zeros(3, np.float32)}, "shape"),
        ({"skill": 0, "params": np.full(4, 1.5, np.float32)}, "[-1, 1]"),
        ({"skill": 0, "params": np.array([0, np.nan, 0, 0], np.float32)}, "NaN"),
        ({"skill": "grasp", "params": np.zeros(4, np.float32)}, "must be an int"),
        ({"skill": 0}, "an action is a dict"),
        ([0, 1], "an action is a dict"),
    ],
)
def test_bad_actions_raise_clear_errors(tool_env: ToolUseEnv, action: object,
                                        message: str) -> None:
    tool_env.reset(seed=0)
    state = tool_env._state().copy()
    with pytest.raises(InvalidActionError, match=None) as err:
        tool_env.step(action)  # type: ignore[arg-type]
    assert message in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(InvalidActionError):
        tool_env.is_feasible(action)  # type: ignore[arg-type]
    assert np.array_equal(state, tool_env._state()) and tool_env.steps == 0


def test_unknown_task_and_options_raise(tool_env: ToolUseEnv) -> None:
    with pytest.raises(InvalidActionError, match="allowed: red, blue, stack, tool-use"):
        daf.make("tool-use", task="purple")
    with pytest.raises(InvalidActionError, match="unknown task"):
        tool_env.reset(seed=0, options={"task": "green"})
    with pytest.raises(InvalidActionError, match="obs mode"):
        daf.make("tool-use", obs="depth")
    with pytest.raises(InvalidActionError, match="unknown env"):
        daf.make("kitchenette")


def test_registered_with_gymnasium() -> None:
    import gymnasium as gym

    env = gym.make("daf/ToolUse-v0", task="red")
    obs, info = env.reset(seed=0)
    assert info["task"] == "red" and obs["state"].shape == (30,)
    env.close()


@pytest.mark.parametrize("placement", ["centred", "offset"])
def test_placement_option_decides_where_place_puts_the_object(placement: str) -> None:
    env = ToolUseEnv(task="stack", placement=placement, render_mode=None)
    env.reset(seed=0)
    spec = env.library.skills[env.library.index("place(cube1)")]
    assert spec.dim == (0 if placement == "centred" else 2)
    top = 2 * S.TARGET_HALF[2]
    tx, ty = S.TARGET_CENTER
    place_body(env, "cube1", (tx, ty, top + S.CUBE1_HALF[2]))
    place_body(env, "cube2", (0.3, -0.1, S.CUBE2_HALF[2]))
    env.step(act(env, "grasp(cube2)", [0.01, -0.005, 0.04]))  # off the cube's centre
    assert env.held == "cube2"
    # the offset run puts blue's centre beyond red's 0.025 half-width, where it cannot rest
    _, _, _, _, info = env.step(act(env, "place(cube1)",
                                    None if placement == "centred" else [0.04, 0.04]))
    assert info["feasible"] and env.held is None
    assert env.goal_reached("stack") == (placement == "centred")
    if placement == "centred":
        blue, red = env.poses()["cube2"][0], env.poses()["cube1"][0]
        assert np.hypot(blue[0] - red[0], blue[1] - red[1]) < 0.01
    env.close()


def test_unknown_placement_raises() -> None:
    with pytest.raises(InvalidActionError, match="unknown placement 'middle'; allowed: offset, "
                                                 "centred"):
        daf.make("tool-use", placement="middle")
