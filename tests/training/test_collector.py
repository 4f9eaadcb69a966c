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
        return dict(self.env.open_action())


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


class OraclePolicy:
    """The privileged Tool-Use oracle as a collector policy (tests only)."""

    def __init__(self, env: Any, task: str) -> None:
        from daf.agents.oracle import ToolUseOracle

        self.env, self.task, self.oracle = env, task, ToolUseOracle(seed=0)

    def begin_episode(self, obs: Mapping[str, Any]) -> None:
        self.oracle.reset(self.env, dict(obs), {}, task=self.task)

    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        return self.oracle.act(dict(obs), {})


def test_all_goal_labels_say_which_goal_holds_at_the_end_of_each_episode() -> None:
    env = daf.make("tool-use", task="red")
    lib = env.library
    goals = {t: lib.goal_skill(t) for t in ("red", "blue", "stack")}
    (ep,) = SerialCollector(env, goal_labels="all").collect(OraclePolicy(env, "red"), [3],
                                                            task="red")
    assert ep.success
    # the own goal first (afforded), then every other goal skill of the library (not)
    tail = len(ep) - ep.env_steps
    assert tail == 3
    assert list(ep.skills[-3:]) == [goals["red"], *sorted([goals["blue"], goals["stack"]])]
    np.testing.assert_array_equal(ep.feasible[-3:], [1, 0, 0])
    assert all((ep.obs[-1] == ep.obs[-k]).all() for k in (2, 3))  # all at the final state
    (own,) = SerialCollector(env).collect(OraclePolicy(env, "red"), [3], task="red")
    assert len(own) == ep.env_steps + 1  # the goal step alone
    np.testing.assert_array_equal(own.skills, ep.skills[:-2])
    # a failed episode ends with every goal skill, each labelled by the env
    walk = RandomSkillPolicy(lib, np.random.default_rng(0))
    (failed,) = SerialCollector(env, goal_labels="all").collect(walk, [4], task="blue")
    assert not failed.success and len(failed) == failed.env_steps + 3
    assert sorted(failed.skills[-3:]) == sorted(goals.values())
    np.testing.assert_array_equal(failed.feasible[-3:], [0, 0, 0])
    env.close()


def test_unknown_goal_labels_are_rejected() -> None:
    import pytest

    with pytest.raises(ValueError, match="goal_labels must be one of own, all"):
        SerialCollector(daf.make("synthetic"), goal_labels="some")


def test_every_step_goal_labels_say_which_goals_hold_at_each_rows_observation() -> None:
    env = daf.make("synthetic", num_locks=3)
    assert isinstance(env, LockChainEnv)
    collector = SerialCollector(env, goal_labels="every-step")
    (ep,) = collector.collect(ChainOracle(env), [5])
    assert ep.goals is not None and ep.goals.shape == (len(ep), 1)
    # one label per row, taken at the row's observation: the chain is open only in the
    # final state (the goal step's row)
    np.testing.assert_array_equal(ep.goals[:, 0], ep.obs[:, :3].min(axis=1))
    np.testing.assert_array_equal(ep.goals[:, 0], [0, 0, 0, 1])
    walk = RandomSkillPolicy(env.library, np.random.default_rng(0))
    for failed in collector.collect(walk, [1, 2]):
        assert failed.goals is not None
        np.testing.assert_array_equal(failed.goals[:, 0], failed.obs[:, :3].min(axis=1))
    # other settings keep no goal labels
    assert SerialCollector(env, goal_labels="all").collect(walk, [1])[0].goals is None


def test_every_step_goal_labels_of_a_task_mixture() -> None:
    env = daf.make("tool-use", task="red")
    lib = env.library
    collector = SerialCollector(env, goal_labels="every-step")
    (ep,) = collector.collect(OraclePolicy(env, "red"), [3], task="red")
    (plain,) = SerialCollector(env, goal_labels="all").collect(OraclePolicy(env, "red"), [3],
                                                               task="red")
    # the rows are those of "all"; each now says which of red, blue and stack holds
    np.testing.assert_array_equal(ep.skills, plain.skills)
    assert ep.goals is not None and ep.goals.shape == (len(ep), len(lib.tasks))
    red, blue, stack = (lib.tasks.index(t) for t in ("red", "blue", "stack"))
    np.testing.assert_array_equal(ep.goals[:, red], [0] * ep.env_steps + [1, 1, 1])
    assert not ep.goals[:, [blue, stack]].any()
    # where a goal skill was attempted, its label and the goal label of its task agree
    for t in range(ep.env_steps, len(ep)):
        task = next(k for k, name in enumerate(lib.tasks)
                    if lib.goal_skill(name) == ep.skills[t])
        assert ep.goals[t, task] == ep.feasible[t]
    env.close()


def test_affordance_probes_are_labelled_by_the_checker_at_each_rows_state() -> None:
    from daf.planning.explore import FeasibleWalk

    env = daf.make("synthetic", num_locks=3)
    lib = env.library
    collector = SerialCollector(env, affordance_probes=3)
    walk = FeasibleWalk(lib, np.random.default_rng(0), collector.is_feasible)
    episodes = collector.collect(walk, [1, 2, 3])
    plain = SerialCollector(env).collect(
        FeasibleWalk(lib, np.random.default_rng(0), env.is_feasible), [1, 2, 3])
    goal = lib.goal_skill("chain")
    made = afforded = 0
    for seed, ep, same in zip([1, 2, 3], episodes, plain, strict=True):
        # probes ride on the rows: the episode is the one recorded without them
        np.testing.assert_array_equal(ep.skills, same.skills)
        np.testing.assert_array_equal(ep.obs, same.obs)
        np.testing.assert_array_equal(ep.feasible, same.feasible)
        assert ep.probe_skills is not None and ep.probe_params is not None
        assert ep.probe_labels is not None and ep.probe_labels.shape == (len(ep), 3)
        assert not (ep.probe_skills == goal).any()
        assert np.abs(ep.probe_params).max() <= 1.0
        np.testing.assert_array_equal(ep.probe_params * (1 - lib.param_mask()[ep.probe_skills]),
                                      0.0)
        # replay: every executed step's row (and only those, plus the final state's first
        # goal step) carries probes, each labelled as the checker answers in that state
        env.reset(seed=seed)
        tail = len(ep) - int(ep.success)  # goal_labels="own": one goal step after a success
        probed = ep.probe_labels[:, 0] >= 0
        assert int(probed[:tail].sum()) == ep.env_steps
        for t in range(len(ep)):
            if not probed[t]:
                assert (ep.probe_labels[t] == -1).all()
                continue
            for k, theta, label in zip(ep.probe_skills[t], ep.probe_params[t],
                                       ep.probe_labels[t], strict=True):
                assert float(env.is_feasible({"skill": int(k), "params": theta})) == label
            if t < tail:
                env.step({"skill": int(ep.skills[t]), "params": ep.params[t]})
        made += int(probed.sum()) * 3
        afforded += int(ep.probe_labels[probed].sum())
    assert (collector.probes, collector.probes_afforded) == (made, afforded)
    assert 0 < afforded < made  # both outcomes are kept
    assert plain[0].probe_labels is None
    # after a success the final state's probes ride on the goal step (its only row)
    assert isinstance(env, LockChainEnv)
    (won,) = collector.collect(ChainOracle(env), [5])
    assert won.success and won.probe_labels is not None and won.probe_skills is not None
    assert (won.probe_labels >= 0).all() and len(won) == won.env_steps + 1
    for k, theta, label in zip(won.probe_skills[-1], won.probe_params[-1],  # type: ignore[index]
                               won.probe_labels[-1], strict=True):
        assert float(env.is_feasible({"skill": int(k), "params": theta})) == label
