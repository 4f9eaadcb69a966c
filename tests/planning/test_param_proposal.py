"""The learned parameter proposal f_theta (ModelConfig.param_bins, PlannerConfig.param_proposal):
its fit to afforded parameters, the planner's draws from it, and the errors around it."""

from __future__ import annotations

import copy
from dataclasses import replace

import pytest
import torch

import daf
from daf.configs import get_config as preset
from daf.envs.base import SkillEnv
from daf.models import DAFModel, ModelConfig
from daf.models.errors import ModelConfigError
from daf.planning import PlannerConfig, PlannerConfigError, ShootingPlanner
from daf.training.config import ConfigError
from daf.training.envs import obs_shape
from daf.training.overshooting import TensorBatch, goal_reaching_steps, overshooting_loss
from daf.training.validation import validate

BINS = 10


def _lock_chain() -> tuple[SkillEnv, tuple[int, ...]]:
    env = daf.make("synthetic", num_locks=3)
    return env, obs_shape(env)


def _model(bins: int = BINS, seed: int = 0) -> tuple[DAFModel, SkillEnv]:
    env, shape = _lock_chain()
    torch.manual_seed(seed)
    model = DAFModel(env.library, shape, ModelConfig(latent_dim=16, hidden_dim=32, rnn_dim=32,
                                                     param_bins=bins))
    return model, env


def test_param_proposal_fits_the_afforded_parameters_only() -> None:
    """Skill 1 is executed feasibly with theta_0 in [0.2, 0.4) and fails with theta_0 near
    -0.8: f_theta puts its mass on the afforded bins, not on the failed attempts'."""
    model, env = _model()
    lib = env.library
    b = 64
    obs = torch.randn(b, *obs_shape(env))
    gen = torch.Generator().manual_seed(0)
    feasible = (torch.arange(b) % 2 == 0).float()[:, None]  # (B, 1)
    good = 0.2 + 0.2 * torch.rand(b, generator=gen)
    bad = -0.8 + 0.05 * torch.rand(b, generator=gen)
    params = torch.zeros(b, 1, lib.max_params)
    params[:, 0, 0] = torch.where(feasible[:, 0] > 0, good, bad)
    skills = torch.ones(b, 1, dtype=torch.long)
    batch = TensorBatch(obs, skills, params, feasible, torch.ones(b, 1))
    fitted = copy.deepcopy(model)
    adam = torch.optim.Adam(fitted.parameters(), lr=3e-3)
    first = None
    for _ in range(200):
        terms = overshooting_loss(fitted, batch)
        assert terms.param_proposal is not None
        first = float(terms.param_proposal.detach()) if first is None else first
        adam.zero_grad()
        terms.total.backward()
        adam.step()
    with torch.no_grad():
        probs = torch.softmax(fitted.param_logits(fitted.encode(obs[:4]), skills[:4, 0]), -1)
    # theta in [0.2, 0.4) is bins 6 and 7 of 10 equal bins of [-1, 1]; -0.8 is bin 1
    assert float(probs[:, 0, 6:8].sum(dim=-1).min()) > 0.9
    assert float(probs[:, 0, 1].max()) < 0.02
    after = overshooting_loss(fitted, batch).param_proposal
    assert after is not None and first is not None and float(after.detach()) < first


def test_goal_reaching_steps_are_those_after_which_a_goal_became_afforded() -> None:
    """Step h counts when some goal label goes 0 -> 1 from o_h to o_{h+1} inside the
    episode; unknown labels (-1), labels already 1, steps whose successor lies outside the
    episode and the window's last step do not."""
    goals = torch.tensor([
        [[0, 0], [0, 1], [0, 1], [1, 1]],   # steps 0 (goal 1) and 2 (goal 0) reach a goal
        [[-1, 0], [1, 0], [1, 0], [1, 0]],  # -1 -> 1 is not a reach; nothing else changes
        [[0, 0], [0, 0], [1, 0], [1, 1]],   # step 1 reaches goal 0, step 2's successor is out
    ], dtype=torch.float32)
    mask = torch.tensor([[1, 1, 1, 1], [1, 1, 1, 1], [1, 1, 1, 0]], dtype=torch.float32)
    b, h = mask.shape
    batch = TensorBatch(torch.zeros(b, 3), torch.zeros(b, h, dtype=torch.long),
                        torch.zeros(b, h, 1), torch.ones(b, h), mask, goals=goals)
    expected = torch.tensor([[1, 0, 1, 0], [0, 0, 0, 0], [0, 1, 0, 0]], dtype=torch.float32)
    assert torch.equal(goal_reaching_steps(batch), expected)
    with pytest.raises(ValueError, match="goal labels of every step"):
        goal_reaching_steps(replace(batch, goals=None))


def _fit_param_proposal(goal_weight: float) -> torch.Tensor:
    """f_theta of skill 1 fitted where every theta_0 is afforded, uniform over [-1, 1], but
    only the eighth of the attempts with theta_0 in [0.6, 0.8) (bin 8 of 10) reached a goal;
    returns its probability of bin 8."""
    model, env = _model()
    b = 128
    gen = torch.Generator().manual_seed(1)
    hit = torch.arange(b) % 8 == 0
    theta = torch.where(hit, 0.6 + 0.2 * torch.rand(b, generator=gen),
                        2 * torch.rand(b, generator=gen) - 1)
    params = torch.zeros(b, 2, env.library.max_params)
    params[:, 0, 0] = theta
    goals = torch.zeros(b, 2, 1)
    goals[:, 1, 0] = hit.float()
    feasible = torch.tensor([1.0, 0.0]).expand(b, 2)  # f_theta is fitted on step 0 only
    obs = torch.zeros(b, *obs_shape(env))
    batch = TensorBatch(obs, torch.ones(b, 2, dtype=torch.long), params, feasible,
                        torch.ones(b, 2), goals=goals)
    torch.manual_seed(0)
    adam = torch.optim.Adam(model.parameters(), lr=3e-3)
    for _ in range(300):
        terms = overshooting_loss(model, batch, param_goal_weight=goal_weight)
        assert terms.param_proposal is not None
        adam.zero_grad()
        terms.param_proposal.backward()
        adam.step()
    with torch.no_grad():
        probs = torch.softmax(model.param_logits(model.encode(obs[:1]),
                                                 torch.ones(1, dtype=torch.long)), -1)
    return probs[0, 0, 8]


def test_goal_weight_moves_f_theta_to_the_parameters_that_reached_a_goal() -> None:
    """Unweighted, f_theta learns the afforded distribution: bin 8 gets about 1/8 + 7/80 =
    0.21. With the goal-reaching steps weighing 21, about 0.78 of the weight is on it."""
    plain, weighted = _fit_param_proposal(0.0), _fit_param_proposal(20.0)
    assert 0.1 < float(plain) < 0.35
    assert float(weighted) > 0.6


def test_a_model_without_param_bins_has_no_param_term() -> None:
    model, env = _model(bins=0)
    b = 8
    batch = TensorBatch(torch.randn(b, *obs_shape(env)), torch.ones(b, 2, dtype=torch.long),
                        torch.zeros(b, 2, env.library.max_params), torch.ones(b, 2),
                        torch.ones(b, 2))
    assert overshooting_loss(model, batch).param_proposal is None
    with pytest.raises(RuntimeError, match="no parameter proposal"):
        model.param_logits(torch.zeros(1, 16), torch.zeros(1, dtype=torch.long))


def _peaked(model: DAFModel, peak: int) -> DAFModel:
    """f_theta that puts nearly all mass on bin ``peak`` of every dimension."""
    m = copy.deepcopy(model).eval()
    assert m.param_proposal is not None
    last = m.param_proposal.net[-1]
    assert isinstance(last, torch.nn.Linear)
    with torch.no_grad():
        last.weight.zero_()
        bias = torch.full((m.max_params, BINS), -20.0)
        bias[:, peak] = 20.0
        last.bias.copy_(bias.reshape(-1))
    return m


def _first_params(planner: ShootingPlanner, obs: torch.Tensor, goal: int) -> torch.Tensor:
    s = planner.sample(obs, goal, torch.Generator().manual_seed(3))
    return s.params[:, :, 0][s.skills < 3]  # theta_0 of every sampled open(lock) step


@pytest.mark.parametrize("share", [0.0, 0.5, 1.0])
def test_planner_draws_the_share_of_parameters_from_f_theta(share: float) -> None:
    model, env = _model()
    lib = env.library
    m = _peaked(model, peak=7)  # theta in [0.4, 0.6)
    obs, _ = env.reset(seed=0)
    x = torch.as_tensor(obs["state"])[None]
    cfg = PlannerConfig(num_samples=2000, horizon=4, param_proposal=share, bound=False)
    theta = _first_params(ShootingPlanner(m, lib, cfg), x, lib.goal_skill("chain"))
    in_bin = ((theta >= 0.4) & (theta < 0.6)).float().mean()
    expected = share + (1 - share) * 0.1  # uniform draws land there one time in ten
    assert float(in_bin) == pytest.approx(expected, abs=0.03)
    assert float(theta.abs().max()) <= 1.0


def test_branch_and_bound_with_param_proposal_chooses_the_full_rollouts_plan() -> None:
    model, env = _model()
    lib = env.library
    m = _peaked(model, peak=2)
    last = m.affordance.net[-1]
    assert isinstance(last, torch.nn.Linear)
    with torch.no_grad():
        last.weight.mul_(20.0)
    cfg = PlannerConfig(num_samples=256, horizon=5, param_proposal=0.5)
    bounded = ShootingPlanner(m, lib, cfg)
    full = ShootingPlanner(m, lib, replace(cfg, bound=False))
    goal = lib.goal_skill("chain")
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        g1, g2 = torch.Generator().manual_seed(seed), torch.Generator().manual_seed(seed)
        a, b = bounded.plan(obs["state"], goal, g1), full.plan(obs["state"], goal, g2)
        assert a.skills == b.skills
        assert a.all_params is not None and b.all_params is not None
        torch.testing.assert_close(torch.as_tensor(a.all_params), torch.as_tensor(b.all_params))
        assert torch.equal(g1.get_state(), g2.get_state())


def test_param_proposal_errors_name_the_field() -> None:
    with pytest.raises(ModelConfigError, match="model.param_bins must be 0"):
        ModelConfig(param_bins=1).validate()
    with pytest.raises(PlannerConfigError, match=r"planner.param_proposal must be in \[0, 1\]"):
        PlannerConfig(param_proposal=1.5).validate()
    model, env = _model(bins=0)
    with pytest.raises(PlannerConfigError, match="needs a model with a parameter proposal"):
        ShootingPlanner(model, env.library, PlannerConfig(param_proposal=0.5))
    cfg = preset("synthetic-fast")
    with pytest.raises(ConfigError, match="set model.param_bins > 0"):
        validate(replace(cfg, planner=replace(cfg.planner, param_proposal=0.5)))
    validate(replace(cfg, model=replace(cfg.model, param_bins=8),
                     planner=replace(cfg.planner, param_proposal=0.5)))
    with pytest.raises(ConfigError, match=r"optim.param_goal_weight must be a number in"):
        validate(replace(cfg, optim=replace(cfg.optim, param_goal_weight=-1.0)))
    binned = replace(cfg, model=replace(cfg.model, param_bins=8),
                     optim=replace(cfg.optim, param_goal_weight=5.0))
    with pytest.raises(ConfigError, match="needs model.param_bins > 0 and loop.goal_labels"):
        validate(binned)  # synthetic-fast labels the own goal step only
    with pytest.raises(ConfigError, match="needs model.param_bins > 0 and loop.goal_labels"):
        validate(replace(binned, model=cfg.model,
                         loop=replace(cfg.loop, goal_labels="every-step")))
    validate(replace(binned, loop=replace(cfg.loop, goal_labels="every-step")))
