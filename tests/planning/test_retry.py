"""Not repeating a failed attempt: FailedAttempts, the planners' ``avoid`` and MPC."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import torch

import daf
from daf.models import DAFModel, ModelConfig
from daf.planning import PlannerConfig, PlannerConfigError, ShootingPlanner
from daf.planning.policy import FailedAttempts, PlannerPolicy
from daf.planning.returns import ReturnPlanner
from daf.planning.shooting import Plan


def _model(reward_head: bool = False) -> tuple[DAFModel, Any]:
    env = daf.make("synthetic", task="chain")
    torch.manual_seed(0)
    cfg = ModelConfig(latent_dim=16, hidden_dim=32, num_layers=2, rnn_dim=32,
                      reward_head=reward_head)
    return DAFModel(env.library, env.observation_space["state"].shape, cfg).eval(), env


def test_failed_attempts_last_while_the_observation_stays_the_same() -> None:
    memory = FailedAttempts()
    a, b = np.zeros(3, np.float32), np.ones(3, np.float32)
    assert memory.before(a) == []
    memory.acted({"skill": 1, "params": np.array([0.5], np.float32)})
    (failed,) = memory.before(a)  # the same observation again: the attempt changed nothing
    assert failed[0] == 1 and failed[1].tolist() == [0.5]
    memory.acted({"skill": 2, "params": np.array([0.0], np.float32)})
    assert [k for k, _ in memory.before(a)] == [1, 2]
    memory.acted({"skill": 1, "params": np.array([0.5], np.float32)})
    assert memory.before(b) == []  # something changed: start afresh
    memory.reset()
    assert memory.before(b) == []


@pytest.mark.parametrize("method", ["daf", "gc-planet"])
def test_planners_never_choose_a_first_step_near_an_avoided_attempt(method: str) -> None:
    model, env = _model(reward_head=method == "gc-planet")
    lib = env.library
    cls = ShootingPlanner if method == "daf" else ReturnPlanner
    radius = 0.3
    planner: Any = cls(model, lib, PlannerConfig(num_samples=256, horizon=4, uniform_mix=0.5,
                                                 retry_radius=radius))
    off: Any = cls(model, lib, PlannerConfig(num_samples=256, horizon=4, uniform_mix=0.5))
    obs = env.reset(seed=0)[0]["state"]
    goal = lib.goal_skill("chain")
    free = planner.plan(obs, goal, torch.Generator().manual_seed(0))
    avoid = [(free.skill, free.params)]
    for seed in range(5):
        plan = planner.plan(obs, goal, torch.Generator().manual_seed(seed), avoid=avoid)
        assert not (plan.skill == free.skill
                    and np.abs(plan.params - free.params).max() <= radius)
    # retry_radius = 0 switches it off: the same plan as without the list
    again = off.plan(obs, goal, torch.Generator().manual_seed(0), avoid=avoid)
    assert again.skill == free.skill and np.array_equal(again.params, free.params)
    env.close()


def test_mpc_passes_its_failed_attempts_to_the_planner() -> None:
    env = daf.make("synthetic", task="chain")
    lib = env.library

    class Recording:
        def __init__(self) -> None:
            self.avoided: list[int] = []

        def plan(self, obs: np.ndarray, goal: int, generator: torch.Generator,
                 avoid: Any = ()) -> Plan:
            self.avoided.append(len(avoid))
            return Plan(skill=0, params=np.zeros(lib.max_params, np.float32), skills=(0, goal),
                        score=1.0)

    planner = Recording()
    policy = PlannerPolicy(planner, lib, torch.Generator())
    obs, _ = env.reset(seed=0)
    policy.begin_episode(obs)
    policy(obs)
    policy(obs)  # unchanged: the first attempt failed
    policy(obs)
    policy.begin_episode(obs)  # a new episode forgets
    policy(obs)
    assert planner.avoided == [0, 1, 2, 0]
    env.close()


@pytest.mark.parametrize("value", [-0.1, 3.0, True])
def test_retry_radius_outside_its_range_is_rejected(value: Any) -> None:
    with pytest.raises(PlannerConfigError, match="planner.retry_radius must be in"):
        PlannerConfig(retry_radius=value).validate()
