from __future__ import annotations

import numpy as np
import torch

import daf
from daf.models import DAFModel, ModelConfig
from daf.planning import RandomSkillPolicy
from daf.training.buffer import ReplayBuffer
from daf.training.collector import SerialCollector
from daf.training.overshooting import TensorBatch, overshooting_loss, rollout_latents


def _batch(batch_size: int = 64, horizon: int = 5) -> tuple[DAFModel, TensorBatch]:
    env = daf.make("synthetic", num_locks=3)
    episodes = SerialCollector(env).collect(
        RandomSkillPolicy(env.library, np.random.default_rng(0)), list(range(20))
    )
    shape = tuple(env.observation_space["state"].shape)
    buf = ReplayBuffer(shape, env.library.max_params, capacity=10_000)
    buf.add(episodes)
    b = buf.sample(batch_size, horizon, np.random.default_rng(0))
    torch.manual_seed(0)
    model = DAFModel(env.library, shape, ModelConfig(latent_dim=16, hidden_dim=32, rnn_dim=32))
    tensors = (b.obs, b.skills, b.params, b.feasible, b.mask)
    return model, TensorBatch(*(torch.from_numpy(x) for x in tensors))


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
