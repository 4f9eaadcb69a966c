"""scripts/probe_rollout_decoder.py: per window step, the state decoder's error on the
rollout's latents and on the encoder's reading of that step's own frame."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch
from script_loader import load_script

import daf
from daf.models import ModelConfig
from daf.models.world_model import DAFModel
from daf.planning import RandomSkillPolicy
from daf.training.buffer import ReplayBuffer
from daf.training.collector import SerialCollector
from daf.training.overshooting import TensorBatch, overshooting_loss

SMALL = ModelConfig(encoder="resnet", latent_dim=16, hidden_dim=32, rnn_dim=32,
                    conv_channels=(8, 16), conv_strides=(2, 1), obs_decoder=True,
                    decoder_target="state")


def _batch_and_model(seed: int) -> tuple[TensorBatch, DAFModel, int]:
    """Windows of a random walk's image episodes (with the states recorded) and an untrained
    image model with a decoder of the state; and the state's length."""
    env = daf.make("synthetic", num_locks=3, obs="image", image_size=32)
    episodes = SerialCollector(env, record_states=True).collect(
        RandomSkillPolicy(env.library, np.random.default_rng(seed)), list(range(6)))
    buf = ReplayBuffer((32, 32, 3), env.library.max_params, capacity=1000,
                       state_dim=env.state_dim)
    buf.add(episodes)
    batch = TensorBatch.from_batch(buf.sample(16, 4, np.random.default_rng(0),
                                              window_obs=True))
    torch.manual_seed(0)
    model = DAFModel(env.library, (32, 32, 3), SMALL, state_dim=env.state_dim)
    env.close()
    return batch, model, env.state_dim


def test_errors_match_the_training_term_and_the_first_step_is_the_encoders() -> None:
    script = load_script("probe_rollout_decoder")
    batch, model, state_dim = _batch_and_model(0)
    rollout, read = script.decode_errors(model, batch, script.window_latents(model, batch))
    assert rollout.shape == read.shape == (16, 4, state_dim)
    np.testing.assert_allclose(rollout[:, 0], read[:, 0], rtol=1e-5)  # z_1 = f_enc(o_1)
    assert not np.allclose(rollout[:, 1:], read[:, 1:])  # then f_trans, not f_enc
    mask = batch.mask.numpy()
    term = overshooting_loss(model, batch, reconstruction_weight=1.0).reconstruction
    assert term is not None
    assert float(term.detach()) == pytest.approx(float((rollout.sum(-1) * mask).sum() / mask.sum()),
                                                 rel=1e-5)
    with pytest.raises(ValueError, match="frames of every step"):
        script.window_latents(model, replace(batch, window_obs=None))
    with pytest.raises(ValueError, match="states of every step"):
        script.decode_errors(model, replace(batch, states=None),
                             script.window_latents(model, batch))


def test_affordance_bce_of_the_first_step_is_the_encoders_and_matches_training() -> None:
    script = load_script("probe_rollout_decoder")
    batch, model, _ = _batch_and_model(1)
    rollout, read = script.affordance_bce(model, batch, script.window_latents(model, batch))
    assert rollout.shape == read.shape == (16, 4)
    np.testing.assert_allclose(rollout[:, 0], read[:, 0], rtol=1e-5)
    mask = batch.mask.numpy()
    term = overshooting_loss(model, batch).affordance
    assert float(term.detach()) == pytest.approx(float((rollout * mask).sum() / mask.sum()),
                                                 rel=1e-5)
