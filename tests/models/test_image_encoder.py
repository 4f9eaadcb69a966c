from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterator
from dataclasses import replace

import numpy as np
import pytest
import torch

import daf
from daf.models import DAFModel, ModelConfig, ModelConfigError
from daf.models.encoder import ResNetEncoder, SpatialSoftmax
from daf.models.world_model import obs_tensor
from daf.planning import PlannerConfig, RandomSkillPolicy, ShootingPlanner
from daf.training.buffer import ReplayBuffer
from daf.training.collector import SerialCollector
from daf.training.overshooting import TensorBatch, overshooting_loss, rollout_latents

LIB = daf.make("synthetic").library
#: a small ResNet so the tests stay fast; the defaults are exercised by the shape tests
SMALL = ModelConfig(encoder="resnet", latent_dim=16, hidden_dim=32, rnn_dim=32,
                    conv_channels=(8, 16), conv_strides=(2, 1))


@pytest.fixture(autouse=True)
def one_thread() -> Iterator[None]:
    """Convolutions on a busy machine run many times slower with more threads than free
    cores (threads spin waiting for each other); one thread keeps these tests fast."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def _frames(b: int, size: int, seed: int = 0) -> torch.Tensor:
    gen = torch.Generator().manual_seed(seed)
    return torch.randint(0, 256, (b, size, size, 3), dtype=torch.uint8, generator=gen)


def test_default_resnet_encodes_kitchen_frames_from_uint8_and_float() -> None:
    torch.manual_seed(0)
    enc = ResNetEncoder((128, 128, 3), ModelConfig(encoder="resnet"))
    assert enc.feature_size == (16, 16)
    x = _frames(2, 128)
    z = enc(x)
    assert z.shape == (2, 64) and z.dtype == torch.float32
    # a float frame on the env's 0..255 scale encodes exactly like its uint8 original
    torch.testing.assert_close(enc(x.float()), z, rtol=0, atol=0)
    assert enc(x[None]).shape == (1, 2, 64)  # leading dims are kept


def test_spatial_softmax_finds_a_bright_spot_and_follows_it() -> None:
    h, w = 9, 17
    xs, ys = torch.linspace(-1, 1, w), torch.linspace(-1, 1, h)
    keypoints = SpatialSoftmax(temperature=0.05)

    def spot(row: int, col: int) -> torch.Tensor:
        img = torch.zeros(1, 1, h, w)  # one "feature channel": the image's brightness
        img[0, 0, row, col] = 1.0
        return keypoints(img)[0]  # (x, y)

    left, right, low = spot(2, 3), spot(2, 12), spot(7, 3)
    torch.testing.assert_close(left, torch.stack([xs[3], ys[2]]), atol=1e-3, rtol=0)
    torch.testing.assert_close(right, torch.stack([xs[12], ys[2]]), atol=1e-3, rtol=0)
    torch.testing.assert_close(low, torch.stack([xs[3], ys[7]]), atol=1e-3, rtol=0)
    # random features: every coordinate is an expectation over the grid, inside [-1, 1]
    out = SpatialSoftmax()(10 * torch.randn(4, 6, h, w))
    assert out.shape == (4, 12) and out.abs().max() <= 1.0


def test_keypoints_of_the_resnet_move_with_a_bright_spot_in_the_frame() -> None:
    torch.manual_seed(0)
    enc = ResNetEncoder((64, 64, 3), SMALL)
    frames = torch.zeros(2, 64, 64, 3, dtype=torch.uint8)
    frames[0, 20:28, 8:16] = 255
    frames[1, 20:28, 44:52] = 255
    with torch.no_grad():
        kp = enc.keypoints(enc.features(frames))  # (2, 2C)
    assert kp.abs().max() <= 1.0
    c = kp.shape[1] // 2
    # the spot moved right (by 36 of 64 columns) and not down: the keypoints move right
    dx = kp[1, :c] - kp[0, :c]
    dy = kp[1, c:] - kp[0, c:]
    assert dx.mean() > 0.2
    assert dx.abs().mean() > 3 * dy.abs().mean()


def test_gradients_reach_every_conv_and_the_temperature() -> None:
    torch.manual_seed(0)
    enc = ResNetEncoder((64, 64, 3), SMALL)
    enc(_frames(4, 64)).square().sum().backward()
    convs = [m for m in enc.modules() if isinstance(m, torch.nn.Conv2d)]
    assert len(convs) >= 5  # stem + 2 blocks x 2 convs (+ projections)
    for conv in convs:
        assert conv.weight.grad is not None and conv.weight.grad.abs().sum() > 0
    assert enc.keypoints.log_temperature.grad is not None
    assert enc.keypoints.log_temperature.grad.abs() > 0


def test_overshooting_loss_from_pixels_decreases_on_a_fixed_batch() -> None:
    env = daf.make("synthetic", num_locks=3, obs="image", image_size=64)
    episodes = SerialCollector(env).collect(
        RandomSkillPolicy(env.library, np.random.default_rng(0)), list(range(6)))
    buf = ReplayBuffer((64, 64, 3), env.library.max_params, capacity=1000)
    buf.add(episodes)
    assert buf.obs.dtype == np.uint8
    b = buf.sample(16, 4, np.random.default_rng(0))
    batch = TensorBatch(*(torch.from_numpy(x) for x in
                          (b.obs, b.skills, b.params, b.feasible, b.mask)))
    assert batch.obs.dtype == torch.uint8  # uint8 all the way into the encoder
    torch.manual_seed(0)
    model = DAFModel(env.library, (64, 64, 3), SMALL)
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    first = float(overshooting_loss(model, batch).total.detach())
    for _ in range(15):
        terms = overshooting_loss(model, batch)
        opt.zero_grad()
        terms.total.backward()
        opt.step()
    last = float(overshooting_loss(model, batch).total.detach())
    assert last < 0.8 * first


def test_resnet_config_survives_a_json_round_trip() -> None:
    cfg = ModelConfig(encoder="resnet", conv_channels=(8, 16, 16), conv_strides=(2, 2, 1))
    back = ModelConfig(**json.loads(json.dumps(dataclasses.asdict(cfg))))
    assert back == cfg and back.conv_channels == (8, 16, 16)


@pytest.mark.parametrize(
    "cfg, field",
    [
        (ModelConfig(encoder="resnet", conv_channels=()), "conv_channels"),
        (ModelConfig(encoder="resnet", conv_channels=(16, 0, 32)), "conv_channels"),
        (ModelConfig(encoder="resnet", conv_strides=(2, 1)), "conv_strides"),
        (ModelConfig(encoder="resnet", conv_strides=(2, 3, 1)), "conv_strides"),
        (ModelConfig(encoder="resnet", blocks_per_stage=0), "blocks_per_stage"),
        (ModelConfig(encoder="resnet", stem_stride=4, stem_kernel=3), "stem_kernel"),
        (ModelConfig(encoder="vit"), "encoder"),  # type: ignore[arg-type]
    ],
)


def test_bad_resnet_config_is_one_line_naming_the_field(cfg: ModelConfig, field: str) -> None:
    with pytest.raises(ModelConfigError, match=f"model.{field}") as err:
        DAFModel(LIB, (64, 64, 3), cfg)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    "encoder, shape, match",
    [
        ("resnet", (12,), "needs an RGB image"),
        ("resnet", (64, 64), "needs an RGB image"),
        ("resnet", (64, 64, 4), "needs an RGB image"),
        ("mlp", (64, 64, 3), "state vector.*model.encoder='resnet'"),
        ("resnet", (8, 8, 3), "at least 2x2"),
    ],
)


def test_encoder_and_observation_shape_must_match(encoder: str, shape: tuple[int, ...],
                                                  match: str) -> None:
    cfg = ModelConfig(encoder=encoder)  # type: ignore[arg-type]
    cfg.validate()  # the config alone is fine; the observation does not fit it
    with pytest.raises(ModelConfigError, match=match) as err:
        DAFModel(LIB, shape, cfg)
    assert "\n" not in str(err.value)


def test_planners_get_uint8_frames_and_state_vectors_float32() -> None:
    frame = _frames(1, 64)[0].numpy()  # (64, 64, 3) uint8, as the env emits it
    assert obs_tensor(frame).dtype == torch.uint8
    assert obs_tensor(np.zeros(5, np.float64)).dtype == torch.float32
    torch.manual_seed(0)
    model = DAFModel(LIB, (64, 64, 3), SMALL)
    seen: list[torch.dtype] = []
    model.encoder.register_forward_pre_hook(lambda _m, args: seen.append(args[0].dtype))
    planner = ShootingPlanner(model, LIB, PlannerConfig(num_samples=16, horizon=3))
    plan = planner.plan(frame, LIB.goal_skill("chain"), torch.Generator().manual_seed(0))
    assert seen == [torch.uint8] and 0 <= plan.skill < LIB.num_skills


def test_state_decoder_from_pixels_learns_the_recorded_states() -> None:
    """decoder_target="state": an image model decodes the env's state vector, recorded on
    every row by the collector, and the reconstruction term fits it from pixels."""
    env = daf.make("synthetic", num_locks=3, obs="image", image_size=32)
    episodes = SerialCollector(env, record_states=True).collect(
        RandomSkillPolicy(env.library, np.random.default_rng(0)), list(range(6)))
    assert all(e.states is not None and e.states.shape == (len(e), env.state_dim)
               for e in episodes)
    buf = ReplayBuffer((32, 32, 3), env.library.max_params, capacity=1000,
                       state_dim=env.state_dim)
    buf.add(episodes)
    b = buf.sample(16, 4, np.random.default_rng(0))
    assert b.states is not None and b.window_obs is None  # no frames of every step
    states = torch.from_numpy(b.states)
    batch = TensorBatch(torch.from_numpy(b.obs), torch.from_numpy(b.skills),
                        torch.from_numpy(b.params), torch.from_numpy(b.feasible),
                        torch.from_numpy(b.mask), states=states)
    cfg = replace(SMALL, obs_decoder=True, decoder_target="state")
    with pytest.raises(ModelConfigError, match="state_dim"):
        DAFModel(env.library, (32, 32, 3), cfg)
    torch.manual_seed(0)
    model = DAFModel(env.library, (32, 32, 3), cfg, state_dim=env.state_dim)
    assert model.decode_obs(torch.zeros(2, cfg.latent_dim)).shape == (2, env.state_dim)
    with pytest.raises(ValueError, match="states"):
        overshooting_loss(model, replace(batch, states=None), reconstruction_weight=1.0)
    first = overshooting_loss(model, batch, reconstruction_weight=1.0).reconstruction
    with torch.no_grad():  # the term is g(z_h) against the recorded state of every step
        z = rollout_latents(model, batch)
        sq = ((model.decode_obs(z.reshape(-1, cfg.latent_dim)).reshape(16, 4, -1)
               - states) ** 2).sum(-1)
    assert first is not None
    torch.testing.assert_close(first.detach(), (sq * batch.mask).sum() / batch.mask.sum())
    valid = states[batch.mask.bool()]
    constant = float(((valid - valid.mean(0)) ** 2).sum(-1).mean())  # the best constant's
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    for _ in range(100):
        terms = overshooting_loss(model, batch, reconstruction_weight=1.0)
        opt.zero_grad()
        terms.total.backward()
        opt.step()
    last = overshooting_loss(model, batch, reconstruction_weight=1.0).reconstruction
    assert last is not None and float(last.detach()) < 0.9 * constant
