from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

import daf
from daf.baselines.gc_planet import evaluate_snapshot
from daf.baselines.returns import ReturnPlanner
from daf.configs import get_config as preset
from daf.envs.synthetic import LockChainEnv
from daf.models import DAFModel, ModelConfig
from daf.planning import PlannerConfig
from daf.planning.explore import FeasibleWalk
from daf.training import ConfigError, train
from daf.training.buffer import ReplayBuffer
from daf.training.collector import SerialCollector
from daf.training.config import LoopConfig, RunConfig
from daf.training.logger import read_csv
from daf.training.overshooting import TensorBatch, gc_planet_loss, reward_targets
from daf.training.validation import validate

BIG = 30.0


def _env() -> LockChainEnv:
    env = daf.make("synthetic", num_locks=2, window=0.6)
    assert isinstance(env, LockChainEnv)
    return env


def _buffer(env: LockChainEnv, episodes: int = 40) -> ReplayBuffer:
    rng = np.random.default_rng(0)
    walk = FeasibleWalk(env.library, rng, env.is_feasible, tries=30)
    eps = SerialCollector(env).collect(walk, list(range(episodes)))
    assert sum(e.success for e in eps) >= 5  # the batch must hold reward labels
    buf = ReplayBuffer((env.num_locks + 2,), env.library.max_params, capacity=10_000)
    buf.add(eps)
    return buf


def _tensors(buf: ReplayBuffer, batch: int, horizon: int) -> TensorBatch:
    b = buf.sample(batch, horizon, np.random.default_rng(1))
    return TensorBatch(*(torch.from_numpy(x) for x in
                         (b.obs, b.skills, b.params, b.feasible, b.mask, b.task)))


def test_reward_labels_sit_exactly_on_the_recorded_goal_steps() -> None:
    env = _env()
    buf = _buffer(env)
    goal = env.library.goal_skill("chain")
    batch = _tensors(buf, 512, 4)
    target, valid = reward_targets(torch.tensor([goal]), batch)
    # a goal step is the last row of its (successful) episode and has label a = 1
    last_row = np.r_[buf.episode[1:] != buf.episode[:-1], True]
    goal_rows = (buf.skills == goal) & (buf.feasible == 1.0)
    assert np.array_equal(goal_rows, goal_rows & last_row) and goal_rows.any()
    assert float(target.sum()) > 0
    assert torch.equal(target * batch.mask, target)  # never outside the episode
    assert torch.equal(valid, batch.mask)
    old = replace(batch, task=torch.full_like(batch.task, -1))  # type: ignore[arg-type]
    assert float(reward_targets(torch.tensor([goal]), old)[1].sum()) == 0.0


def test_reward_loss_decreases_on_a_fixed_batch() -> None:
    env = _env()
    batch = _tensors(_buffer(env), 128, 5)
    torch.manual_seed(0)
    cfg = ModelConfig(latent_dim=16, hidden_dim=32, rnn_dim=32, reward_head=True)
    model = DAFModel(env.library, (env.num_locks + 2,), cfg)
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    with torch.no_grad():
        first = gc_planet_loss(model, batch)
    for _ in range(80):
        terms = gc_planet_loss(model, batch)
        opt.zero_grad()
        terms.total.backward()  # type: ignore[no-untyped-call]
        opt.step()
    with torch.no_grad():
        last = gc_planet_loss(model, batch)
    assert float(last.reward) < 0.5 * float(first.reward)
    assert float(last.proposal) < float(first.proposal)
    assert float(last.reward_at_goal) > float(last.reward_elsewhere) + 0.3


class StepRewardModel:
    """z counts steps; the reward of task 0 is 1 only after a wiggle at the second step."""

    def __init__(self, num_skills: int, wiggle: int) -> None:
        self.num_skills = num_skills
        self.wiggle = wiggle
        self.goal_skills = torch.tensor([num_skills - 1])

    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.zeros(obs.shape[0], 2)  # [steps taken, last skill was wiggle]

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        return z

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        return s

    def transition(
        self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        return torch.stack([s[:, 0] + 1, (skill == self.wiggle).float()], dim=1)

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        return torch.full((z.shape[0],), BIG)  # never consulted by the return planner

    def proposal_logits(self, z: torch.Tensor) -> torch.Tensor:
        return torch.zeros(z.shape[0], self.num_skills)

    def reward_logits(self, z: torch.Tensor, task: torch.Tensor) -> torch.Tensor:
        hit = (z[:, 0] == 2) & (z[:, 1] == 1) & (task == 0)
        return torch.where(hit, BIG, -BIG)


def test_return_planner_picks_the_plan_the_reward_model_prefers() -> None:
    env = _env()
    lib = env.library
    wiggle = lib.index("wiggle(handle)")
    model = StepRewardModel(lib.num_skills, wiggle)
    planner = ReturnPlanner(model, lib, PlannerConfig(num_samples=512, horizon=3))
    obs = np.zeros(env.num_locks + 2, dtype=np.float32)
    gen = torch.Generator().manual_seed(0)
    plan = planner.plan(obs, lib.goal_skill("chain"), gen)
    assert plan.skills[1] == wiggle and len(plan.skills) == 3
    assert plan.score == pytest.approx(1.0, abs=1e-6)
    assert plan.all_params is not None and plan.all_params.shape == (3, lib.max_params)
    samples = planner.sample_returns(torch.zeros(1, 4), 0, gen)
    expected = (samples.skills[:, 1] == wiggle).float()
    assert torch.allclose(samples.returns, expected, atol=1e-6)
    with pytest.raises(ValueError, match="not the goal skill"):
        planner.plan(obs, wiggle, gen)


def test_gc_planet_config_needs_reward_head_and_an_f_a_free_explorer() -> None:
    cfg = preset("synthetic-gcplanet")
    validate(cfg)
    with pytest.raises(ConfigError, match="reward_head"):
        validate(replace(cfg, model=replace(cfg.model, reward_head=False)))
    with pytest.raises(ConfigError, match="feasible-walk"):
        validate(replace(cfg, loop=replace(cfg.loop, explorer="affordance")))
    for name in ("tool-use-gcplanet", "stack-gcplanet"):
        p, daf_p = preset(name), preset(name.replace("gcplanet", "paper"))
        assert p.method == "gc-planet" and p.model.reward_head
        # everything but the method, the model's head and the goal labels (GC-PlaNet reads
        # its sparse reward off the goal step and has no affordances to label) is DAF's
        assert p.loop.goal_labels == "own"
        assert replace(p, method="daf", model=daf_p.model,
                       loop=replace(p.loop, goal_labels=daf_p.loop.goal_labels)) == daf_p


def _tiny_gc_planet(**loop: Any) -> RunConfig:
    """The synthetic GC-PlaNet preset at CI size, N = 32, with these loop fields."""
    cfg = preset("synthetic-gcplanet")
    return replace(
        cfg,
        optim=replace(cfg.optim, batch_size=16, updates_per_iter=4),
        planner=PlannerConfig(num_samples=32, horizon=4),
        loop=LoopConfig(seed_episodes=10, rollouts_per_iter=4, explore_epsilon=0.3,
                        explorer="feasible-walk", checkpoint_every=8, **loop),
    )


def test_tiny_gc_planet_run_trains_and_evaluates_through_the_loop(tmp_path: Path) -> None:
    cfg = _tiny_gc_planet(total_episodes=22, eval_every=8, eval_episodes=3)
    run = tmp_path / "run"
    summary = train(cfg, run)
    assert summary.episodes == 22 and summary.last_eval is not None
    train_rows = read_csv(run / "train.csv")
    assert {"loss_reward", "reward_at_goal"} <= set(train_rows[0])
    assert all(np.isfinite(float(r["loss"])) for r in train_rows)
    eval_rows = read_csv(run / "eval.csv")
    assert [int(r["episodes"]) for r in eval_rows] == [14, 18, 22]
    snap = run / "checkpoints" / "model_000022.pt"
    again = evaluate_snapshot(snap, episodes=3, seed=cfg.loop.eval_seed)
    assert again.success["chain"] == pytest.approx(float(eval_rows[-1]["success/chain"]))


@pytest.mark.parametrize("override, field", [({"length_penalty": 0.5}, "planner.length_penalty"),
                                             ({"param_proposal": 0.5}, "planner.param_proposal")])
def test_eval_refuses_shooting_options_for_gc_planet(tmp_path: Path, override: dict[str, object],
                                                     field: str) -> None:
    from daf.training.checkpoint import PolicyFile, save_policy
    from daf.training.envs import make_env, obs_shape
    from daf.training.evaluate import evaluate_checkpoint

    cfg = preset("synthetic-gcplanet")
    env = make_env(cfg.env)
    model = DAFModel(env.library, obs_shape(env), cfg.model)
    path = tmp_path / "gc.pt"
    save_policy(path, PolicyFile(cfg, env.library, obs_shape(env), model.state_dict(), 0))
    env.close()
    with pytest.raises(ConfigError, match=f"{field} applies to DAF's shooting planner only"):
        evaluate_checkpoint(path, episodes=1, seed=0, planner_overrides=override)


def test_a_gc_planet_run_evaluates_with_its_evaluation_n(
        tmp_path: Path, evaluated_planners: list[Any]) -> None:
    cfg = _tiny_gc_planet(total_episodes=14, eval_every=4, eval_episodes=2,
                          eval_num_samples=40)
    train(cfg, tmp_path / "run")
    seen = {(type(p).__name__, p.cfg.num_samples) for p in evaluated_planners}
    assert evaluated_planners and seen == {("ReturnPlanner", 40)}
