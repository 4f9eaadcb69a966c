"""The planner's bfloat16 arithmetic: same plans scored (almost) the same, every method runs."""

from __future__ import annotations

from dataclasses import replace
from typing import Literal

import numpy as np
import pytest
import torch

import daf
from daf.baselines.returns import ReturnPlanner
from daf.envs.base import SkillEnv
from daf.models import DAFModel, ModelConfig
from daf.planning import PlannerConfig, PlannerConfigError, ShootingPlanner
from daf.training.envs import obs_shape


def _model(
    dynamics: Literal["recurrent", "mlp"], reward_head: bool = False
) -> tuple[DAFModel, SkillEnv]:
    env = daf.make("synthetic", task="chain")
    torch.manual_seed(0)
    cfg = ModelConfig(latent_dim=16, hidden_dim=32, num_layers=2, dynamics=dynamics,
                      rnn_dim=32, reward_head=reward_head)
    model = DAFModel(env.library, obs_shape(env), cfg).eval()
    return model, env


@pytest.mark.parametrize("dynamics", ["recurrent", "mlp"])
def test_bf16_scores_the_same_plans_within_bf16_rounding(
    dynamics: Literal["recurrent", "mlp"],
) -> None:
    model, env = _model(dynamics)
    lib = env.library
    fp32 = ShootingPlanner(model, lib, PlannerConfig(num_samples=64, horizon=4))
    bf16 = ShootingPlanner(model, lib, PlannerConfig(num_samples=64, horizon=4,
                                                     precision="bfloat16"))
    obs = torch.as_tensor(env.reset(seed=0)[0]["state"]).unsqueeze(0)
    goal = lib.goal_skill("chain")
    samples = fp32.sample(obs, goal, torch.Generator().manual_seed(0))
    z1 = model.encode(obs)
    ref = fp32.score(z1, samples.skills, samples.params, goal, samples.goal_params)
    low = bf16.score(z1, samples.skills, samples.params, goal, samples.goal_params)
    assert low.dtype == torch.float32 and torch.equal(ref, samples.log_scores)
    assert not torch.equal(low, ref)  # the arithmetic did change
    assert torch.allclose(low, ref, atol=0.05, rtol=0.05)
    plan = bf16.plan(obs[0].numpy(), goal, torch.Generator().manual_seed(0))
    assert plan.skills[-1] == goal and 0.0 <= plan.score <= 1.0
    env.close()


def test_gc_planet_planner_runs_in_bf16() -> None:
    model, env = _model("recurrent", reward_head=True)
    cfg = PlannerConfig(num_samples=32, horizon=3)
    obs = env.reset(seed=0)[0]["state"]
    goal = env.library.goal_skill("chain")
    ref = ReturnPlanner(model, env.library, cfg).plan(obs, goal, torch.Generator().manual_seed(1))
    low = ReturnPlanner(model, env.library, replace(cfg, precision="bfloat16")).plan(
        obs, goal, torch.Generator().manual_seed(1))
    assert isinstance(low.params, np.ndarray) and low.params.dtype == np.float32
    assert abs(low.score - ref.score) < 0.05 * max(1.0, ref.score)
    # its confidence is the best per-step reward probability, not the return
    assert ref.completion is not None and 0.0 < ref.confidence <= min(1.0, ref.score)
    env.close()


def test_unknown_precision_is_a_one_line_error() -> None:
    with pytest.raises(PlannerConfigError, match="planner.precision must be one of float32, "
                                                 "bfloat16, got 'float16'"):
        PlannerConfig(precision="float16").validate()
