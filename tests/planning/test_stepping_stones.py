"""SteppingStones: chains of other tasks' goals for episodes the model cannot plan for yet."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest
import torch

import daf
from daf.planning.explore import SteppingStones
from daf.planning.policy import EpsilonExplore
from daf.planning.shooting import Plan
from daf.skills.library import SkillLibrary, SkillSpec
from daf.training.collector import SerialCollector
from daf.training.config import ConfigError, LoopConfig, RunConfig
from daf.training.validation import validate

TASKS = ("red", "blue", "stack")
LIB = SkillLibrary(
    skills=(
        SkillSpec("move", "thing", (0.0,), (1.0,), ("x",)),
        *(SkillSpec("done", t, goal_for=(t,)) for t in TASKS),
    ),
    tasks=TASKS,
)


class FakePlanner:
    """Scores each task's best plan from a table; records which goal each call asked for."""

    def __init__(self, scores: dict[str, float]) -> None:
        self.scores = scores
        self.asked: list[str] = []

    def plan(self, obs: np.ndarray, goal: int, generator: torch.Generator) -> Plan:
        task = LIB.skills[goal].obj
        self.asked.append(task)
        return Plan(skill=0, params=np.zeros(1, np.float32), skills=(0, goal),
                    score=self.scores[task])


class FakeWorld:
    """Which goals hold now (what the feasibility checker answers for goal skills)."""

    def __init__(self) -> None:
        self.holds: set[str] = set()

    def is_feasible(self, action: dict[str, Any]) -> bool:
        spec = LIB.skills[int(action["skill"])]
        return spec.obj in self.holds if spec.is_goal else True


def _stones(scores: dict[str, float], prob: float = 1.0) -> tuple[SteppingStones, FakePlanner,
                                                                  FakeWorld]:
    planner, world = FakePlanner(scores), FakeWorld()
    stones = SteppingStones(planner, LIB, TASKS, world.is_feasible, torch.Generator(),
                            np.random.default_rng(0), prob=prob)
    return stones, planner, world


def _obs(task: str) -> dict[str, Any]:
    return {"task": LIB.task_index(task), "state": np.zeros(2, np.float32)}


def test_unplannable_task_plans_to_reachable_goals_first_then_its_own() -> None:
    stones, planner, world = _stones({"red": 0.9, "blue": 0.1, "stack": 0.01})
    stones.begin_episode(_obs("stack"))
    assert stones.chain == ["red", "stack"]  # blue is not reachable: not a stone
    planner.asked.clear()
    stones(_obs("stack"))
    stones(_obs("stack"))
    assert planner.asked == ["red", "red"]  # red's goal does not hold yet
    assert stones.last_confidence == 0.9  # of the plan it chose: red's (for unsure steps)
    world.holds.add("red")
    stones(_obs("stack"))
    assert planner.asked[-1] == "stack" and stones.last_confidence == 0.01
    world.holds.discard("red")  # a reached stone is not revisited
    stones(_obs("stack"))
    assert planner.asked[-1] == "stack"
    assert stones.chained_episodes == 1


def test_every_reachable_stone_comes_before_the_own_goal_in_some_order() -> None:
    orders = set()
    for seed in range(20):
        planner, world = FakePlanner({"red": 0.9, "blue": 0.8, "stack": 0.0}), FakeWorld()
        stones = SteppingStones(planner, LIB, TASKS, world.is_feasible, torch.Generator(),
                                np.random.default_rng(seed), prob=1.0)
        stones.begin_episode(_obs("stack"))
        assert stones.chain[-1] == "stack" and sorted(stones.chain[:-1]) == ["blue", "red"]
        orders.add(tuple(stones.chain))
    assert len(orders) == 2


@pytest.mark.parametrize("scores, prob", [
    ({"red": 0.9, "blue": 0.9, "stack": 0.5}, 1.0),  # the own task is plannable already
    ({"red": 0.1, "blue": 0.1, "stack": 0.0}, 1.0),  # nothing learned yet: no stones
    ({"red": 0.9, "blue": 0.9, "stack": 0.0}, 0.0),  # chaining switched off
])
def test_no_chain_means_plain_mpc_for_the_own_goal(scores: dict[str, float],
                                                   prob: float) -> None:
    stones, planner, _ = _stones(scores, prob)
    stones.begin_episode(_obs("stack"))
    assert stones.chain == ["stack"] and stones.chained_episodes == 0
    planner.asked.clear()
    stones(_obs("stack"))
    assert planner.asked == ["stack"]


def test_lead_chains_put_reachable_goals_in_front_of_a_plannable_task() -> None:
    planner, world = FakePlanner({"red": 0.9, "blue": 0.8, "stack": 0.0}), FakeWorld()
    stones = SteppingStones(planner, LIB, TASKS, world.is_feasible, torch.Generator(),
                            np.random.default_rng(0), prob=0.0, lead_prob=1.0)
    stones.begin_episode(_obs("blue"))
    assert stones.chain == ["red", "blue"]  # stack is not reachable: not a stone
    assert (stones.led_episodes, stones.chained_episodes) == (1, 0)
    planner.asked.clear()
    stones(_obs("blue"))
    assert planner.asked == ["red"]
    stones.begin_episode(_obs("stack"))  # not plannable, and chain_prob is 0
    assert stones.chain == ["stack"] and stones.chained_episodes == 0


@pytest.mark.parametrize("lead", [0.0, 0.3])
def test_lead_prob_leaves_unplannable_chains_and_their_draws_alone(lead: float) -> None:
    """With lead_prob = 0 the chains are those of chain_prob alone, draw for draw; a
    positive lead_prob adds chains to plannable tasks, whose own goal comes last."""
    def chains(lead_prob: float) -> list[tuple[str, ...]]:
        planner, world = FakePlanner({"red": 0.9, "blue": 0.8, "stack": 0.0}), FakeWorld()
        stones = SteppingStones(planner, LIB, TASKS, world.is_feasible, torch.Generator(),
                                np.random.default_rng(7), prob=0.5,
                                lead_prob=lead_prob)
        out = []
        for task in ["stack", "red", "stack", "blue"] * 10:
            stones.begin_episode(_obs(task))
            out.append(tuple(stones.chain))
        return out

    base, mixed = chains(0.0), chains(lead)
    if lead == 0.0:
        assert base == mixed
    stack_chains = [c for c in base if c[-1] == "stack"]
    assert 0 < sum(len(c) > 1 for c in stack_chains) < len(stack_chains)
    led = [c for c in mixed if c[-1] != "stack" and len(c) > 1]
    assert (len(led) > 0) == (lead > 0)
    assert all(c[-1] not in c[:-1] for c in led)


def test_the_collector_starts_every_episode_of_a_wrapped_policy() -> None:
    class Counting:
        def __init__(self) -> None:
            self.begun: list[int] = []
            self.lib = env.library

        def begin_episode(self, obs: dict[str, Any]) -> None:
            self.begun.append(int(obs["task"]))

        def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
            return {"skill": 0, "params": np.zeros(self.lib.max_params, np.float32)}

    env = daf.make("synthetic", task="chain")
    inner = Counting()
    policy = EpsilonExplore(inner, inner, 0.5, np.random.default_rng(0))
    SerialCollector(env).collect(policy, seeds=[0, 1, 2], task="chain")
    assert len(inner.begun) == 6  # once as the policy, once as the explorer, per episode
    env.close()


@pytest.mark.parametrize("field, value", [("chain_prob", 1.5), ("chain_prob", True),
                                          ("lead_prob", 2.0),
                                          ("unsure_below", -0.5), ("unsure_epsilon", 1.1)])
def test_chain_fields_outside_the_unit_interval_are_rejected(field: str, value: Any) -> None:
    from dataclasses import replace

    cfg = RunConfig(loop=replace(LoopConfig(), **{field: value}))
    with pytest.raises(ConfigError, match=f"loop.{field} must be in"):
        validate(cfg)


class Unsure:
    """A policy whose every plan is predicted to complete with ``confidence``."""

    def __init__(self, confidence: float, skill: int) -> None:
        self.last_confidence, self.skill = confidence, skill

    def __call__(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        return {"skill": self.skill, "params": np.zeros(1, np.float32)}


@pytest.mark.parametrize("confidence, explored", [(0.05, True), (0.5, False)])
def test_unsure_steps_go_to_the_explorer(confidence: float, explored: bool) -> None:
    policy = EpsilonExplore(Unsure(confidence, 0), Unsure(1.0, 1), 0.0,
                            np.random.default_rng(0), unsure_below=0.1, unsure_epsilon=1.0)
    skills = [policy({"task": 0})["skill"] for _ in range(20)]
    assert skills == [1 if explored else 0] * 20
    assert policy.unsure_steps == (20 if explored else 0)
    # with probability unsure_epsilon: about half of the unsure steps at 0.5
    half = EpsilonExplore(Unsure(0.05, 0), Unsure(1.0, 1), 0.0, np.random.default_rng(0),
                          unsure_below=0.1, unsure_epsilon=0.5)
    n = sum(half({"task": 0})["skill"] for _ in range(400))
    assert 150 < n < 250 and half.unsure_steps == n


def test_without_unsure_exploration_the_draws_are_plain_epsilon() -> None:
    def skills(unsure_below: float = 0.0, unsure_epsilon: float = 0.0) -> list[int]:
        policy = EpsilonExplore(Unsure(0.0, 0), Unsure(1.0, 1), 0.3,
                                np.random.default_rng(5), unsure_below, unsure_epsilon)
        return [policy({"task": 0})["skill"] for _ in range(50)]

    assert skills() == skills(unsure_below=0.0, unsure_epsilon=0.9)
    assert skills() != skills(unsure_below=0.1, unsure_epsilon=0.9)


def test_unsure_steps_can_go_to_their_own_explorer() -> None:
    # epsilon steps to explorer 1, unsure steps to explorer 2, planned steps stay 0
    policy = EpsilonExplore(Unsure(0.05, 0), Unsure(1.0, 1), 0.5, np.random.default_rng(0),
                            unsure_below=0.1, unsure_epsilon=1.0,
                            unsure_explore=Unsure(1.0, 2))
    skills = [policy({"task": 0})["skill"] for _ in range(200)]
    assert set(skills) == {1, 2} and policy.unsure_steps == skills.count(2)
    sure = EpsilonExplore(Unsure(0.5, 0), Unsure(1.0, 1), 0.5, np.random.default_rng(0),
                          unsure_below=0.1, unsure_epsilon=1.0, unsure_explore=Unsure(1.0, 2))
    assert {sure({"task": 0})["skill"] for _ in range(200)} == {0, 1}


@pytest.mark.parametrize("method, explorer, message", [
    ("daf", "random", "loop.unsure_explorer must be one of"),
    ("gc-planet", "affordance", "loop.unsure_explorer='affordance' uses"),
])
def test_unsure_explorer_is_checked(method: str, explorer: str, message: str) -> None:
    from dataclasses import replace

    from daf.configs import get_config as preset

    base = preset("synthetic-gcplanet" if method == "gc-planet" else "synthetic-fast")
    cfg = replace(base, loop=replace(base.loop, unsure_explorer=explorer))
    with pytest.raises(ConfigError, match=message):
        validate(cfg)
