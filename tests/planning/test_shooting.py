from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

import daf
from daf.envs.synthetic import LockChainEnv, _window_bases
from daf.planning import Plan, PlannerConfig, PlannerConfigError, PlannerPolicy, ShootingPlanner
from daf.skills.library import SkillLibrary
from daf.training.envs import obs_shape

BIG = 30.0


class ChainOracleModel:
    """A hand-written perfect latent model of LockChain: z is the state itself."""

    def __init__(self, env: LockChainEnv) -> None:
        self.k = env.num_locks
        self.window = env.window
        self.bases = torch.tensor(_window_bases(self.k), dtype=torch.float32)
        self.num_skills = env.library.num_skills

    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        return obs

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        return z

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        return s

    def transition(
        self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        out = s.clone()
        rows = torch.nonzero(skill < self.k).squeeze(-1)
        out[rows, skill[rows]] = 1.0  # executed open(lock_k): lock k is open
        return out

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        k = self.k
        opened = z[:, :k] > 0.5  # (B, K)
        centres = (self.bases[None] + 0.3 * z[:, k : k + 1]).clamp(0.15, 0.85)  # (B, K)
        angle = (params[:, 0] + 1) / 2
        lock = skill.clamp(max=k - 1)
        rows = torch.arange(len(skill))
        prev_open = torch.where(lock == 0, torch.ones_like(angle, dtype=torch.bool),
                                opened[rows, (lock - 1).clamp(min=0)])
        in_window = (angle - centres[rows, lock]).abs() <= self.window / 2
        ok_open = ~opened[rows, lock] & prev_open & in_window
        ok = torch.where(skill < k, ok_open, torch.ones_like(ok_open))  # wiggle
        ok = torch.where(skill == k + 1, (params[:, 0] > 0.4) & (params[:, 1] > 0.4), ok)
        ok = torch.where(skill == k + 2, opened.all(dim=1), ok)
        return torch.where(ok, BIG, -BIG)

    def proposal_logits(self, z: torch.Tensor) -> torch.Tensor:
        logits = torch.zeros(z.shape[0], self.num_skills)
        nxt = (z[:, : self.k] > 0.5).sum(dim=1).clamp(max=self.k - 1)
        logits[torch.arange(z.shape[0]), nxt] = 3.0  # favour the next lock
        return logits


class CounterModel:
    """z counts steps taken; every skill is afforded except the goal before two steps."""

    def __init__(self, library: SkillLibrary, goal: int) -> None:
        self.num_skills = library.num_skills
        self.goal = goal

    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.zeros(obs.shape[0], 1)

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        return z

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        return s

    def transition(
        self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        return s + 1.0

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        goal_ok = z[:, 0] >= 2
        return torch.where((skill != self.goal) | goal_ok, BIG, -BIG)

    def proposal_logits(self, z: torch.Tensor) -> torch.Tensor:
        return torch.zeros(z.shape[0], self.num_skills)


def _env(num_locks: int = 3) -> LockChainEnv:
    env = daf.make("synthetic", num_locks=num_locks)
    assert isinstance(env, LockChainEnv)
    return env


def test_samples_are_batched_with_the_documented_shapes() -> None:
    env = _env()
    lib = env.library
    planner = ShootingPlanner(ChainOracleModel(env), lib, PlannerConfig(num_samples=64, horizon=5))
    obs, _ = env.reset(seed=0)
    x = torch.as_tensor(obs["state"])[None]
    out = planner.sample(x, lib.goal_skill("chain"), torch.Generator().manual_seed(0))
    assert out.skills.shape == (64, 4)
    assert out.params.shape == (64, 4, lib.max_params)
    assert out.goal_params.shape == (64, 5, lib.max_params)
    assert out.log_scores.shape == (5, 64)
    # parameters are masked to each skill's dimensions and lie in [-1, 1]
    mask = torch.from_numpy(lib.param_mask())[out.skills]
    assert torch.all(out.params[mask == 0] == 0)
    assert torch.all(out.params.abs() <= 1)


def test_planning_from_a_shared_first_state_scores_as_the_expanded_one() -> None:
    from daf.models import DAFModel, ModelConfig

    env = _env()
    lib = env.library
    torch.manual_seed(0)
    model = DAFModel(lib, obs_shape(env),
                     ModelConfig(latent_dim=8, hidden_dim=32, rnn_dim=16)).eval()
    obs, _ = env.reset(seed=0)
    x = torch.as_tensor(obs["state"])[None]
    goal = lib.goal_skill("chain")
    planner = ShootingPlanner(model, lib, PlannerConfig(num_samples=256, horizon=5))
    shared = planner.sample(x, goal, torch.Generator().manual_seed(3))
    model.shares_first_state = False  # type: ignore[misc]  # the planner expands z_1 to N rows
    expanded = planner.sample(x, goal, torch.Generator().manual_seed(3))
    torch.testing.assert_close(shared.skills, expanded.skills)
    torch.testing.assert_close(shared.log_scores, expanded.log_scores)


def test_same_generator_seed_same_decision() -> None:
    env = _env()
    planner = ShootingPlanner(ChainOracleModel(env), env.library, PlannerConfig(num_samples=128))
    obs, _ = env.reset(seed=1)
    goal = env.library.goal_skill("chain")
    a = planner.plan(obs["state"], goal, torch.Generator().manual_seed(5))
    b = planner.plan(obs["state"], goal, torch.Generator().manual_seed(5))
    assert a.skills == b.skills
    np.testing.assert_array_equal(a.params, b.params)


def test_only_goal_directed_plans_are_chosen_and_shorter_ones_win() -> None:
    env = _env()
    goal = env.library.goal_skill("chain")
    planner = ShootingPlanner(
        CounterModel(env.library, goal), env.library, PlannerConfig(num_samples=200, horizon=6)
    )
    obs, _ = env.reset(seed=0)
    samples = planner.sample(torch.as_tensor(obs["state"])[None], goal,
                             torch.Generator().manual_seed(0))
    # every non-goal skill is afforded, so a plan of only non-goal skills would score 1;
    # only goal-ended candidates are scored, and those ending before step 3 score ~0.
    assert torch.all(samples.log_scores[:2] < -20)
    assert torch.all(samples.log_scores[2:].max(dim=1).values > -1e-6)
    for seed in range(10):
        plan = planner.plan(obs["state"], goal, torch.Generator().manual_seed(seed))
        assert plan.skills[-1] == goal
        assert len(plan.skills) == 3  # the shortest complete plan
        assert plan.skill != goal
        assert plan.score > 0.99


def test_perfect_model_picks_the_feasible_plan() -> None:
    env = _env(num_locks=3)
    lib = env.library
    goal = lib.goal_skill("chain")
    planner = ShootingPlanner(ChainOracleModel(env), lib,
                              PlannerConfig(num_samples=1000, horizon=5, uniform_mix=0.1))
    obs, _ = env.reset(seed=4)
    plan = planner.plan(obs["state"], goal, torch.Generator().manual_seed(0))
    assert plan.skills == (0, 1, 2, goal)
    assert plan.score > 0.99
    assert env.is_feasible({"skill": plan.skill, "params": plan.params})


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_mpc_with_perfect_model_solves_the_env(seed: int) -> None:
    env = _env(num_locks=3)
    planner = ShootingPlanner(ChainOracleModel(env), env.library,
                              PlannerConfig(num_samples=500, horizon=5))
    policy = PlannerPolicy(planner, env.library, torch.Generator().manual_seed(seed))
    obs, _ = env.reset(seed=seed)
    for _ in range(env.step_budget):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        assert info["feasible"]
        if terminated or truncated:
            break
    assert info["success"] and env.steps == 3


@pytest.mark.parametrize(
    "cfg, field",
    [
        (PlannerConfig(num_samples=0), "num_samples"),
        (PlannerConfig(horizon=-1), "horizon"),
        (PlannerConfig(uniform_mix=1.5), "uniform_mix"),
        (PlannerConfig(length_penalty=-0.1), "length_penalty"),
    ],
)


def test_bad_planner_config_names_the_field(cfg: PlannerConfig, field: str) -> None:
    env = _env()
    with pytest.raises(PlannerConfigError, match=f"planner.{field}"):
        ShootingPlanner(ChainOracleModel(env), env.library, cfg)


def _assert_same_plan(a: Plan, b: Plan) -> None:
    assert a.skills == b.skills
    assert a.all_params is not None and b.all_params is not None
    np.testing.assert_allclose(a.all_params, b.all_params)


@pytest.mark.parametrize("penalty", [0.0, 0.02, 0.3])
def test_branch_and_bound_chooses_the_plan_of_the_full_rollout(penalty: float) -> None:
    from daf.models import DAFModel, ModelConfig

    env = _env(num_locks=4)
    lib = env.library
    torch.manual_seed(1)
    model = DAFModel(lib, obs_shape(env),
                     ModelConfig(latent_dim=8, hidden_dim=32, rnn_dim=16)).eval()
    last = model.affordance.net[-1]
    assert isinstance(last, torch.nn.Linear)
    with torch.no_grad():  # affordances far from 0.5, as a trained model's are
        last.weight.mul_(20.0)
    cfg = PlannerConfig(num_samples=256, horizon=6, length_penalty=penalty)
    bounded = ShootingPlanner(model, lib, cfg)
    full = ShootingPlanner(model, lib, replace(cfg, bound=False))
    goal = lib.goal_skill("chain")
    dropped = 0
    for seed in range(12):
        obs, _ = env.reset(seed=seed)
        x = obs["state"]
        g1, g2 = torch.Generator().manual_seed(seed), torch.Generator().manual_seed(seed)
        a, b = bounded.plan(x, goal, g1), full.plan(x, goal, g2)
        _assert_same_plan(a, b)
        assert a.score == pytest.approx(b.score, rel=1e-5)
        # the same random numbers were drawn: the next decision starts alike
        assert torch.equal(g1.get_state(), g2.get_state())
        scores = bounded.sample(torch.as_tensor(x)[None], goal,
                                torch.Generator().manual_seed(seed), bound=True).log_scores
        dropped += int(torch.isinf(scores).sum())
    assert dropped > 0  # plans were dropped, so the comparison tested the bound


class RisingGoalModel(CounterModel):
    """z counts steps; every step is afforded with a probability set by theta_1 (0.5 to
    0.998) and the goal from two steps on, more surely the later: the best candidate often
    ends late, and plans whose bound is close to the best so far still win."""

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        goal = torch.where(z[:, 0] >= 2, 3.0 * (z[:, 0] - 2.0), torch.full_like(z[:, 0], -BIG))
        return torch.where(skill == self.goal, goal, 3.0 + 3.0 * params[:, 0])


@pytest.mark.parametrize("penalty", [0.0, 0.02, 0.3])
def test_branch_and_bound_keeps_plans_that_win_late(penalty: float) -> None:
    # a bound tighter than the true one by 0.1 (log space) changes 12 and 9 of these 12
    # decisions at penalties 0 and 0.02 (checked)
    env = _env()
    lib = env.library
    goal = lib.goal_skill("chain")
    model = RisingGoalModel(lib, goal)
    cfg = PlannerConfig(num_samples=256, horizon=6, length_penalty=penalty)
    bounded = ShootingPlanner(model, lib, cfg)
    full = ShootingPlanner(model, lib, replace(cfg, bound=False))
    for seed in range(12):
        obs, _ = env.reset(seed=seed)
        g1, g2 = torch.Generator().manual_seed(seed), torch.Generator().manual_seed(seed)
        a, b = bounded.plan(obs["state"], goal, g1), full.plan(obs["state"], goal, g2)
        _assert_same_plan(a, b)
        assert torch.equal(g1.get_state(), g2.get_state())


def test_branch_and_bound_with_a_model_that_expands_the_first_state() -> None:
    # the oracle's certain affordances bound every plan before H (the early exit)
    env = _env()
    lib = env.library
    cfg = PlannerConfig(num_samples=128, horizon=5)
    goal = lib.goal_skill("chain")
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        g1, g2 = torch.Generator().manual_seed(seed), torch.Generator().manual_seed(seed)
        a = ShootingPlanner(ChainOracleModel(env), lib, cfg).plan(obs["state"], goal, g1)
        b = ShootingPlanner(ChainOracleModel(env), lib, replace(cfg, bound=False)).plan(
            obs["state"], goal, g2)
        _assert_same_plan(a, b)
        assert torch.equal(g1.get_state(), g2.get_state())


