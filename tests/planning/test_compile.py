"""The compiled planner (``planner.compile``): the same scores as eager, with live weights."""

from __future__ import annotations

import shutil

import pytest
import torch

import daf
from daf.models import DAFModel, ModelConfig
from daf.planning import PlannerConfig, PlannerConfigError, ShootingPlanner
from daf.training.envs import obs_shape

pytestmark = pytest.mark.skipif(shutil.which("g++") is None and shutil.which("c++") is None,
                                reason="torch.compile on CPU needs a C++ compiler")


def test_compiled_planner_scores_like_eager_and_follows_weight_updates() -> None:
    env = daf.make("synthetic", task="chain")
    torch.manual_seed(0)
    cfg = ModelConfig(latent_dim=16, hidden_dim=32, num_layers=2, dynamics="recurrent",
                      rnn_dim=32)
    model = DAFModel(env.library, obs_shape(env), cfg).eval()
    lib, goal = env.library, env.library.goal_skill("chain")
    eager = ShootingPlanner(model, lib, PlannerConfig(num_samples=64, horizon=4))
    fast = ShootingPlanner(model, lib, PlannerConfig(num_samples=64, horizon=4, compile=True))
    obs = torch.as_tensor(env.reset(seed=0)[0]["state"]).unsqueeze(0)

    def both() -> tuple[torch.Tensor, torch.Tensor]:
        a = eager.sample(obs, goal, torch.Generator().manual_seed(1)).log_scores
        b = fast.sample(obs, goal, torch.Generator().manual_seed(1)).log_scores
        return a, b

    a, b = both()
    torch.testing.assert_close(b, a, rtol=1e-4, atol=1e-5)
    with torch.no_grad():  # an optimizer step changes the weights in place
        for p in model.affordance.parameters():
            p.add_(0.05 * torch.randn_like(p))
    a2, b2 = both()
    assert not torch.allclose(a2, a, atol=1e-3)  # the update matters ...
    torch.testing.assert_close(b2, a2, rtol=1e-4, atol=1e-5)  # ... and the compiled one sees it
    env.close()


def test_compile_must_be_a_bool() -> None:
    with pytest.raises(PlannerConfigError, match="planner.compile must be true or false"):
        PlannerConfig(compile="yes").validate()  # type: ignore[arg-type]
