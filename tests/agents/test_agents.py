"""The tasks are solvable in this physics (oracle) and need the right parameters
(plan skeleton with random parameters rarely succeeds)."""

from __future__ import annotations

import pytest

import daf
from daf.agents.oracle import ToolUseOracle
from daf.baselines.plan_skeleton import PlanSkeletonAgent
from daf.rollout import run_episodes
from daf.skills.tool_use import SKELETONS


@pytest.mark.parametrize("task", ["red", "blue", "stack"])
def test_oracle_solves_each_task(task: str) -> None:
    env = daf.make("tool-use", task=task)
    summary = run_episodes(env, ToolUseOracle(seed=1), episodes=3, seed=100)
    env.close()
    assert summary.success_rate == 1.0
    assert summary.mean_steps == len(SKELETONS[task]) - 1  # the goal holds after the last skill


def test_plan_skeleton_baseline_follows_the_skeleton_open_loop() -> None:
    env = daf.make("tool-use", task="red")
    agent = PlanSkeletonAgent(SKELETONS, seed=0)
    obs, info = env.reset(seed=0)
    agent.reset(env, obs, info)
    chosen = [env.library.names[agent.act(obs, info)["skill"]] for _ in range(7)]
    assert chosen[:5] == list(SKELETONS["red"])
    assert chosen[5:] == ["on_target(cube1)"] * 2
    summary = run_episodes(env, PlanSkeletonAgent(SKELETONS, seed=0), episodes=10, seed=0)
    env.close()
    assert summary.success_rate < 0.5
    assert summary.mean_steps == env.step_budget


def test_oracle_plays_another_tasks_skeleton_inside_an_episode() -> None:
    from daf.agents.oracle import ToolUseOracle
    from daf.envs.tool_use import ToolUseEnv

    env = ToolUseEnv(task="stack", render_mode=None)
    obs, info = env.reset(seed=0)
    oracle = ToolUseOracle(seed=0)
    oracle.reset(env, obs, info, task="red")
    first = oracle.act(obs, info)
    # the search ends at red's goal, not the episode's (stack): it finds the whole plan
    assert len(oracle._plan) == len(SKELETONS["red"]) - 2
    obs, _, _, _, info = env.step(first)
    for _ in range(6):
        if env.goal_reached("red"):
            break
        obs, _, terminated, _, info = env.step(oracle.act(obs, info))
        assert not terminated  # red on the target does not end a stack episode
    assert env.goal_reached("red") and not env.goal_reached("stack")
    obs, info = env.reset(seed=0)  # the same, as one call
    obs, info, reached = ToolUseOracle(seed=0).play(env, obs, info, "red", max_steps=7)
    assert reached and not info["success"] and not env.goal_reached("stack")
    env.close()
