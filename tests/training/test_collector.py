from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

import daf
from daf.envs.synthetic import LockChainEnv
from daf.planning import RandomSkillPolicy
from daf.training.collector import SerialCollector


class ChainOracle:
    """Opens the next lock at its window centre (reads env internals; tests only)."""

    def __init__(self, env: LockChainEnv) -> None:
        self.env = env

    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        k = int(np.sum(obs["state"][: self.env.num_locks]))
        return self.env.library.action(f"open(lock_{k})", [self.env.window_centres()[k]])


def test_successful_episode_records_the_goal_step() -> None:
    env = daf.make("synthetic", num_locks=3)
    assert isinstance(env, LockChainEnv)
    (ep,) = SerialCollector(env).collect(ChainOracle(env), [5])
    goal = env.library.goal_skill("chain")
    assert ep.success and ep.env_steps == 3 and len(ep) == 4
    np.testing.assert_array_equal(ep.skills, [0, 1, 2, goal])
    np.testing.assert_array_equal(ep.feasible, [1, 1, 1, 1])
    # o_t is the observation before step t; the goal step sees the final, all-open state
    np.testing.assert_array_equal(ep.obs[:, :3], [[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 1]])


def test_failed_episodes_have_no_goal_step_and_labels_match_the_env() -> None:
    env = daf.make("synthetic", num_locks=3)
    policy = RandomSkillPolicy(env.library, np.random.default_rng(0))
    episodes = SerialCollector(env).collect(policy, [1, 2, 3])
    assert [len(e) for e in episodes] == [e.env_steps for e in episodes]
    for ep in episodes:
        assert not ep.success and len(ep) == env.step_budget
        # an infeasible attempt leaves the next observation unchanged
        for t in range(len(ep) - 1):
            if ep.feasible[t] == 0:
                np.testing.assert_array_equal(ep.obs[t], ep.obs[t + 1])
    # the same seeds give the same episodes
    again = SerialCollector(env).collect(
        RandomSkillPolicy(env.library, np.random.default_rng(0)), [1, 2, 3]
    )
    for a, b in zip(episodes, again, strict=True):
        np.testing.assert_array_equal(a.skills, b.skills)
        np.testing.assert_array_equal(a.obs, b.obs)
