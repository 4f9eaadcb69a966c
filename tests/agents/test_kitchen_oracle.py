"""The Kitchen tasks are solvable in this physics (oracle) and need the right parameters
(the plan skeleton with random parameters fails)."""

from __future__ import annotations

import pytest

import daf
from daf.agents.kitchen_oracle import KitchenOracle
from daf.baselines.plan_skeleton import PlanSkeletonAgent
from daf.rollout import run_episodes
from daf.skills.kitchen import SKELETONS


@pytest.mark.parametrize("task", ["get-tea", "get-coffee"])
def test_oracle_solves_each_task(task: str) -> None:
    env = daf.make("kitchen", task=task)
    summary = run_episodes(env, KitchenOracle(seed=1), episodes=2, seed=100)
    env.close()
    assert summary.success_rate == 1.0
    assert summary.mean_steps == len(SKELETONS[task]) - 1  # the goal holds after the last skill


def test_oracle_needs_the_kitchen_env() -> None:
    env = daf.make("tool-use", task="red")
    obs, info = env.reset(seed=0)
    with pytest.raises(TypeError, match="kitchen env"):
        KitchenOracle().reset(env, obs, info)
    env.close()


def test_plan_skeleton_baseline_rarely_succeeds() -> None:
    env = daf.make("kitchen", task="get-tea")
    agent = PlanSkeletonAgent(env.skeletons, seed=0)  # type: ignore[attr-defined]
    obs, info = env.reset(seed=0)
    agent.reset(env, obs, info)
    chosen = [env.library.names[agent.act(obs, info)["skill"]] for _ in range(6)]
    assert chosen == list(SKELETONS["get-tea"])
    summary = run_episodes(env, PlanSkeletonAgent(SKELETONS, seed=0), episodes=6, seed=0)
    env.close()
    assert summary.success_rate < 0.5


class _Library:
    def index(self, name: str) -> int:
        return "ab".index(name)

    def from_native(self, skill: int, params: object) -> object:
        return params


class _Stuck:
    """An env where no step is feasible and the goal never holds."""

    library = _Library()

    def is_feasible(self, action: object) -> bool:
        return False

    def goal_reached(self, task: str) -> bool:
        return False


def test_best_effort_steps_stay_on_the_skeleton_past_its_end() -> None:
    """When the search finds nothing the oracle proposes best-effort steps; steps whose
    effect it takes for done (here all) must not walk it past the skeleton's last skill,
    as happened when an oracle's steps were interleaved with random walk steps."""
    from daf.agents.skeleton_search import SkeletonSearchOracle

    class Always(SkeletonSearchOracle):
        def propose(self, k: int) -> object:  # type: ignore[override]
            return k

        def progress(self, k: int) -> bool:
            return True

    oracle = Always(max_trials=0)
    oracle.env, oracle._skeleton, oracle._task = _Stuck(), ("a", "b"), "t"
    chosen = [oracle.act({}, {})["skill"] for _ in range(5)]
    assert chosen == [0, 1, 1, 1, 1]
