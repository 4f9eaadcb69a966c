from __future__ import annotations

import copy
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
import torch

import daf
from daf.envs.synthetic import LockChainEnv
from daf.models import DAFModel, ModelConfig
from daf.planning import RandomSkillPolicy
from daf.training.buffer import Episode, ReplayBuffer
from daf.training.collector import SerialCollector
from daf.training.envs import obs_shape
from daf.training.overshooting import (
    TensorBatch,
    goal_label_loss,
    overshooting_loss,
    probe_label_loss,
    rollout_latents,
)


def _setup(batch_size: int = 64, horizon: int = 5, window_obs: bool = False,
           obs_decoder: bool = False) -> tuple[DAFModel, TensorBatch, ReplayBuffer]:
    env = daf.make("synthetic", num_locks=3)
    episodes = SerialCollector(env).collect(
        RandomSkillPolicy(env.library, np.random.default_rng(0)), list(range(20))
    )
    shape = obs_shape(env)
    buf = ReplayBuffer(shape, env.library.max_params, capacity=10_000)
    buf.add(episodes)
    b = buf.sample(batch_size, horizon, np.random.default_rng(0), window_obs=window_obs)
    torch.manual_seed(0)
    model = DAFModel(env.library, shape, ModelConfig(latent_dim=16, hidden_dim=32, rnn_dim=32,
                                                     obs_decoder=obs_decoder))
    t = torch.from_numpy
    batch = TensorBatch(t(b.obs), t(b.skills), t(b.params), t(b.feasible), t(b.mask),
                        task=t(b.task),
                        window_obs=None if b.window_obs is None else torch.from_numpy(b.window_obs))
    return model, batch, buf


def _fit(model: DAFModel, batch: TensorBatch, steps: int, **weights: Any) -> DAFModel:
    """A copy of ``model`` after ``steps`` Adam updates on ``batch`` (``weights``: the extra
    terms of :func:`overshooting_loss`)."""
    m = copy.deepcopy(model)
    adam = torch.optim.Adam(m.parameters(), lr=3e-3)
    for _ in range(steps):
        terms = overshooting_loss(m, batch, **weights)
        adam.zero_grad()
        terms.total.backward()
        adam.step()
    return m


def _batch(batch_size: int = 64, horizon: int = 5) -> tuple[DAFModel, TensorBatch]:
    model, batch, _ = _setup(batch_size, horizon)
    return model, batch


def test_loss_decreases_on_a_fixed_batch() -> None:
    model, batch = _batch()
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    first = overshooting_loss(model, batch)
    for _ in range(60):
        terms = overshooting_loss(model, batch)
        opt.zero_grad()
        terms.total.backward()
        opt.step()
    last = overshooting_loss(model, batch)
    assert float(last.affordance) < 0.5 * float(first.affordance)
    assert float(last.proposal) < float(first.proposal)
    assert float(last.accuracy) > 0.9


def test_latent_is_held_across_infeasible_steps() -> None:
    model, batch = _batch()
    z = rollout_latents(model, batch)  # (B, H, D)
    assert z.shape == (64, 5, 16)
    infeasible = batch.feasible[:, :-1] == 0  # (B, H-1)
    held = (z[:, 1:] - z[:, :-1]).abs().amax(dim=-1) == 0  # (B, H-1)
    assert infeasible.any() and (~infeasible).any()
    assert torch.equal(held[infeasible], torch.ones_like(held[infeasible]))
    assert not held[~infeasible].all()


def test_padding_steps_do_not_count() -> None:
    model, batch = _batch()
    terms = overshooting_loss(model, batch)
    scrambled = TensorBatch(
        obs=batch.obs, skills=batch.skills, params=batch.params,
        feasible=torch.where(batch.mask > 0, batch.feasible, 1 - batch.feasible),
        mask=batch.mask,
    )
    assert (batch.mask == 0).any()
    # flipping labels of padded steps changes nothing ...
    torch.testing.assert_close(overshooting_loss(model, scrambled).total, terms.total)
    # ... flipping a real label does
    real = TensorBatch(obs=batch.obs, skills=batch.skills, params=batch.params,
                       feasible=1 - batch.feasible, mask=batch.mask)
    assert float(overshooting_loss(model, real).affordance) != float(terms.affordance)


def test_window_observations_are_the_rows_of_the_window() -> None:
    _, batch, buf = _setup(window_obs=True)
    plain = buf.sample(64, 5, np.random.default_rng(0))  # the same draws without them
    assert batch.window_obs is not None
    np.testing.assert_array_equal(batch.window_obs[:, 0].numpy(), plain.obs)
    np.testing.assert_array_equal(batch.skills.numpy(), plain.skills)
    # o_2 of a window whose first step was infeasible is o_1 again (the world is unchanged)
    same = (batch.feasible[:, 0] == 0) & (batch.mask[:, 1] == 1)
    assert bool(same.any())
    torch.testing.assert_close(batch.window_obs[same, 1], batch.window_obs[same, 0])


def test_reconstruction_term_teaches_the_dynamics_the_observed_state() -> None:
    model, batch, _ = _setup(window_obs=True, obs_decoder=True)
    off = overshooting_loss(model, batch)
    assert off.reconstruction is None
    first = overshooting_loss(model, batch, reconstruction_weight=2.0)
    assert first.reconstruction is not None and float(first.reconstruction) > 0
    torch.testing.assert_close(first.total, off.total + 2.0 * first.reconstruction)
    first.reconstruction.backward()
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in model.dynamics.parameters())

    def imagined_error(m: DAFModel) -> float:
        """Squared error of g(z_h) on the imagined steps h >= 2 alone."""
        assert batch.window_obs is not None
        with torch.no_grad():
            z = rollout_latents(m, batch)[:, 1:]
            b, h, d = z.shape
            sq = ((m.decode_obs(z.reshape(b * h, d)).reshape(b, h, -1)
                   - batch.window_obs[:, 1:].reshape(b, h, -1)) ** 2).sum(-1)
            mask = batch.mask[:, 1:]
            return float((sq * mask).sum() / mask.sum())

    def train(weight: float) -> tuple[DAFModel, float]:
        m = _fit(model, batch, 100, reconstruction_weight=weight)
        return m, float(overshooting_loss(m, batch).affordance)

    start = imagined_error(model)
    trained, affordance = train(1.0)
    untrained, _ = train(0.0)  # the decoder is not fitted without the term
    assert imagined_error(trained) < 0.2 * start
    assert imagined_error(trained) < 0.2 * imagined_error(untrained)
    assert affordance < 0.5 * float(first.affordance)  # f_A still learns


def _oracle_and_random_episodes(env: LockChainEnv, collector: SerialCollector) -> list[Episode]:
    """15 oracle and 15 random-skill lock-chain episodes, collected by ``collector``."""
    episodes = collector.collect(lambda obs: dict(env.open_action()), list(range(15)))
    episodes += collector.collect(RandomSkillPolicy(env.library, np.random.default_rng(0)),
                                  list(range(15, 30)))
    return episodes


def _goal_batch() -> tuple[DAFModel, TensorBatch, torch.Tensor]:
    """Windows with the goal labels of every step: oracle and random lock-chain episodes."""
    env = daf.make("synthetic", num_locks=2)
    assert isinstance(env, LockChainEnv)
    collector = SerialCollector(env, goal_labels="every-step")
    episodes = _oracle_and_random_episodes(env, collector)
    shape = obs_shape(env)
    buf = ReplayBuffer(shape, env.library.max_params, capacity=10_000, num_tasks=1)
    buf.add(episodes)
    b = buf.sample(128, 4, np.random.default_rng(0))
    assert b.goals is not None
    torch.manual_seed(0)
    model = DAFModel(env.library, shape, ModelConfig(latent_dim=16, hidden_dim=32, rnn_dim=32))
    batch = TensorBatch.from_batch(b)
    assert batch.goals is not None and batch.probe_skills is None
    return model, batch, model.goal_skills


def test_goal_label_term_trains_goal_skills_at_every_rollout_position() -> None:
    model, batch, goals = _goal_batch()
    assert batch.goals is not None
    off = overshooting_loss(model, batch)
    assert off.goal_labels is None  # no goal skills named: no term
    first = overshooting_loss(model, batch, goal_skills=goals)
    assert first.goal_labels is not None and float(first.goal_labels) > 0
    torch.testing.assert_close(first.total, off.total + first.goal_labels)
    # unknown labels and steps outside the window's episode do not count
    hidden = torch.where(batch.mask[..., None] > 0, batch.goals, 1 - batch.goals)
    unknown = batch.goals.clone()
    unknown[0, 0, 0] = -1.0
    for goals_array, same in ((hidden, True), (unknown, False), (1 - batch.goals, False)):
        other = replace(batch, goals=goals_array)
        value = float(goal_label_loss(model, rollout_latents(model, other), other, goals))
        assert (value == pytest.approx(float(first.goal_labels))) == same
    # a model that does not share first states gets every latent once per goal: same term
    model.shares_first_state = False  # type: ignore[misc]
    z = rollout_latents(model, batch)
    torch.testing.assert_close(goal_label_loss(model, z, batch, goals), first.goal_labels)
    del model.shares_first_state
    # every label unknown gives a zero term
    none = replace(batch, goals=torch.full_like(batch.goals, -1.0))
    assert float(goal_label_loss(model, rollout_latents(model, none), none, goals)) == 0.0
    positive = (batch.goals[:, 1:, 0] == 1) & (batch.mask[:, 1:] == 1)
    assert int(positive.sum()) >= 5  # the chain is open at some imagined positions

    def imagined_error(m: DAFModel) -> float:
        """The goal-label BCE on the imagined steps h >= 2 alone."""
        assert batch.goals is not None
        with torch.no_grad():
            later = replace(batch, goals=torch.cat(
                [torch.full_like(batch.goals[:, :1], -1.0), batch.goals[:, 1:]], dim=1))
            return float(goal_label_loss(m, rollout_latents(m, later), later, goals))

    trained = _fit(model, batch, 80, goal_skills=goals)
    untrained = _fit(model, batch, 80)
    assert imagined_error(trained) < 0.5 * imagined_error(untrained)
    assert imagined_error(trained) < 0.2
    assert float(overshooting_loss(trained, batch).affordance) < 0.5 * float(off.affordance)


def _probe_batch() -> tuple[DAFModel, TensorBatch]:
    """Windows with 4 affordance probes per row: oracle and random lock-chain episodes."""
    env = daf.make("synthetic", num_locks=3)
    assert isinstance(env, LockChainEnv)
    collector = SerialCollector(env, affordance_probes=4)
    episodes = _oracle_and_random_episodes(env, collector)
    shape = obs_shape(env)
    buf = ReplayBuffer(shape, env.library.max_params, capacity=10_000, num_probes=4)
    buf.add(episodes)
    b = buf.sample(128, 4, np.random.default_rng(0))
    torch.manual_seed(0)
    model = DAFModel(env.library, shape, ModelConfig(latent_dim=16, hidden_dim=32, rnn_dim=32))
    batch = TensorBatch.from_batch(b)
    assert batch.probe_skills is not None and batch.probe_params is not None
    assert batch.probe_labels is not None and batch.goals is None
    return model, batch


def test_probe_term_trains_f_a_on_the_probes_at_every_rollout_position() -> None:
    model, batch = _probe_batch()
    assert batch.probe_labels is not None
    bare = replace(batch, probe_skills=None, probe_params=None, probe_labels=None)
    off = overshooting_loss(model, bare)
    assert off.probe_labels is None  # no probes in the batch: no term
    first = overshooting_loss(model, batch)
    assert first.probe_labels is not None and float(first.probe_labels.detach()) > 0
    torch.testing.assert_close(first.total, off.total + first.probe_labels)
    # probes not made (-1) and steps outside the window's episode do not count
    labels = batch.probe_labels
    hidden = torch.where((batch.mask[..., None] > 0) | (labels < 0), labels, 1 - labels)
    unknown = labels.clone()
    unknown[labels >= 0] = torch.where(torch.rand(int((labels >= 0).sum())) < 0.5, -1.0,
                                       labels[labels >= 0])
    for probe_labels, same in ((hidden, True), (unknown, False),
                               (torch.where(labels >= 0, 1 - labels, labels), False)):
        other = replace(batch, probe_labels=probe_labels)
        with torch.no_grad():
            value = float(probe_label_loss(model, rollout_latents(model, other), other))
        assert (value == pytest.approx(float(first.probe_labels.detach()))) == same
    none = replace(batch, probe_labels=torch.full_like(labels, -1.0))
    with torch.no_grad():
        assert float(probe_label_loss(model, rollout_latents(model, none), none)) == 0.0
    imagined = (labels[:, 1:] >= 0) & (batch.mask[:, 1:, None] == 1)
    assert int((labels[:, 1:][imagined] == 1).sum()) >= 20  # both outcomes at imagined steps
    assert int((labels[:, 1:][imagined] == 0).sum()) >= 20

    def imagined_error(m: DAFModel) -> float:
        """The probe BCE on the imagined steps h >= 2 alone."""
        with torch.no_grad():
            later = replace(batch, probe_labels=torch.cat(
                [torch.full_like(labels[:, :1], -1.0), labels[:, 1:]], dim=1))
            return float(probe_label_loss(m, rollout_latents(m, later), later))

    trained = _fit(model, batch, 80)
    untrained = _fit(model, bare, 80)
    assert imagined_error(trained) < 0.25 * imagined_error(untrained)
    assert imagined_error(trained) < 0.3


def test_a_tensor_batch_from_a_batch_carries_every_field_and_shares_its_memory() -> None:
    _, _, buf = _setup()
    b = buf.sample(8, 3, np.random.default_rng(0), window_obs=True)
    batch = TensorBatch.from_batch(b)
    for name in ("obs", "skills", "params", "feasible", "mask", "task", "window_obs"):
        array, tensor = getattr(b, name), getattr(batch, name)
        assert tensor is not None and np.shares_memory(array, tensor.numpy()), name
    for name in ("goals", "states", "probe_skills", "probe_params", "probe_labels"):
        assert (getattr(batch, name) is None) == (getattr(b, name) is None), name
    with_states = replace(b, states=np.zeros((8, 3, 2), np.float32))
    assert TensorBatch.from_batch(with_states).states is not None
    assert TensorBatch.from_batch(with_states, states=False).states is None


