from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import daf
from daf.envs.synthetic import LockChainEnv
from daf.skills.library import InvalidActionError


def _open(env: LockChainEnv, k: int) -> dict[str, object]:
    centre = env.window_centres()[k]
    return env.library.action(f"open(lock_{k})", [centre])


@pytest.mark.parametrize("obs", ["state", "image"])
def test_passes_gymnasium_env_checker(obs: str) -> None:
    env = daf.make("synthetic", obs=obs)
    check_env(env, skip_render_check=False)


def test_skeleton_in_order_succeeds_and_ends_episode() -> None:
    env = daf.make("synthetic", num_locks=3)
    assert isinstance(env, LockChainEnv)
    obs, _ = env.reset(seed=3)
    assert obs["state"].shape == (5,)
    for k in range(3):
        assert not env.goal_reached("chain")
        obs, reward, terminated, truncated, info = env.step(_open(env, k))
        assert info["feasible"]
        assert obs["state"][k] == 1.0
    assert terminated and not truncated and reward == 1.0 and info["success"]
    goal = env.library.goal_skill("chain")
    assert env.is_feasible({"skill": goal, "params": np.zeros(env.library.max_params)})
    assert len(env.skeletons["chain"]) == 4


def test_out_of_order_and_off_window_attempts_change_nothing() -> None:
    env = daf.make("synthetic", num_locks=3)
    assert isinstance(env, LockChainEnv)
    obs, _ = env.reset(seed=0)
    before = obs["state"].copy()
    # lock 1 before lock 0: infeasible even with the right angle
    obs, _, _, _, info = env.step(_open(env, 1))
    assert not info["feasible"]
    np.testing.assert_array_equal(obs["state"], before)
    # lock 0 with an angle outside its window
    centre = env.window_centres()[0]
    off = centre + 0.25 if centre < 0.5 else centre - 0.25
    obs, _, _, _, info = env.step(env.library.action("open(lock_0)", [off]))
    assert not info["feasible"]
    np.testing.assert_array_equal(obs["state"], before)
    # opening an already open lock is infeasible
    env.step(_open(env, 0))
    obs, _, _, _, info = env.step(_open(env, 0))
    assert not info["feasible"] and obs["state"][0] == 1.0


def test_windows_depend_on_the_observed_episode_shift() -> None:
    env = daf.make("synthetic")
    assert isinstance(env, LockChainEnv)
    seen = []
    for seed in range(2):
        obs, _ = env.reset(seed=seed)
        seen.append((obs["state"][env.num_locks], env.window_centres()))
    (s0, c0), (s1, c1) = seen
    assert s0 != s1
    assert np.all(np.abs(c0 - c1) > 0.05)  # a fixed angle cannot open the same lock twice


def test_budget_truncates_and_distractors_are_no_ops() -> None:
    env = daf.make("synthetic", num_locks=2)
    obs, _ = env.reset(seed=1)
    assert env.step_budget == 6
    wiggle = env.library.action("wiggle(handle)", [0.3])
    for _ in range(6):
        obs, _, terminated, truncated, info = env.step(wiggle)
        assert info["feasible"] and not terminated
    assert truncated
    assert not env.is_feasible(env.library.action("knock(door)", [0.1, 0.9]))
    assert env.is_feasible(env.library.action("knock(door)", [0.9, 0.9]))


def test_extra_steps_extend_one_episode_beyond_the_horizon() -> None:
    env = daf.make("synthetic", num_locks=2)
    env.reset(seed=1, options={"extra_steps": 3})
    assert (env.horizon, env.step_budget) == (6, 9)
    wiggle = env.library.action("wiggle(handle)", [0.3])
    for _ in range(8):
        assert not env.step(wiggle)[3]
    assert env.step(wiggle)[3]  # truncated at 9
    env.reset(seed=1)
    assert env.step_budget == 6  # granted for that episode only
    for bad in (-1, 1.5, True):
        with pytest.raises(InvalidActionError, match="extra_steps must be an int >= 0"):
            env.reset(seed=1, options={"extra_steps": bad})
    with pytest.raises(InvalidActionError, match=r"allowed: \['extra_steps', 'task'\]"):
        env.reset(seed=1, options={"budget": 3})


def test_same_seed_same_episode() -> None:
    a, b = daf.make("synthetic"), daf.make("synthetic")
    oa, _ = a.reset(seed=7)
    ob, _ = b.reset(seed=7)
    np.testing.assert_array_equal(oa["state"], ob["state"])


@pytest.mark.parametrize("kwargs", [{"num_locks": 0}, {"num_locks": 2.5}, {"window": 0.0}])
def test_bad_arguments_raise_one_line_errors(kwargs: dict[str, object]) -> None:
    with pytest.raises(InvalidActionError, match="must be"):
        daf.make("synthetic", **kwargs)
