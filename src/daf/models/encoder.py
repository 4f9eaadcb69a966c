"""Observation encoders f_enc: z_t = f_enc(o_t).

* :class:`MLPEncoder` for low-dimensional state vectors;
* :class:`ResNetEncoder` for RGB frames: a small ResNet, a spatial softmax (keypoints) and
  an MLP, as in the paper's learner from pixels.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import torch
from torch import nn
from torch.nn import functional as F

from daf.models.config import ENCODERS, ModelConfig
from daf.models.errors import ModelConfigError
from daf.models.mlp import mlp


class MLPEncoder(nn.Module):
    """f_enc for low-dimensional state vectors: an MLP from ``(B, obs_dim)`` to ``(B, D)``."""

    def __init__(self, obs_shape: tuple[int, ...], cfg: ModelConfig) -> None:
        super().__init__()
        if len(obs_shape) != 1:
            raise ModelConfigError(
                f"model.encoder='mlp' needs a state vector observation, got shape "
                f"{tuple(obs_shape)}; use model.encoder='resnet' for images"
            )
        self.net = mlp(obs_shape[0], cfg.hidden_dim, cfg.latent_dim, cfg.num_layers)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)  # type: ignore[no-any-return]  # (B, D)


def _norm(channels: int) -> nn.GroupNorm:
    # GroupNorm: no running statistics, so training batches and the planner's batch of one
    # frame are normalised alike (BatchNorm would differ between train() and eval()).
    return nn.GroupNorm(math.gcd(8, channels), channels)


class ResidualBlock(nn.Module):
    """``relu(x' + g(x))`` with g two 3x3 convs (GroupNorm, ReLU between) and x' = x, or a
    strided 1x1 projection when the stride or the channel count changes."""

    def __init__(self, in_channels: int, out_channels: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(in_channels, out_channels, 3, stride, 1, bias=False)
        self.norm1 = _norm(out_channels)
        self.conv2 = nn.Conv2d(out_channels, out_channels, 3, 1, 1, bias=False)
        self.norm2 = _norm(out_channels)
        self.shortcut: nn.Module = nn.Identity()
        if stride != 1 or in_channels != out_channels:
            self.shortcut = nn.Sequential(
                nn.Conv2d(in_channels, out_channels, 1, stride, bias=False),
                _norm(out_channels),
            )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.norm1(self.conv1(x)))
        y = self.norm2(self.conv2(y))
        return F.relu(y + self.shortcut(x))


class SpatialSoftmax(nn.Module):
    """Expected image coordinates of each feature channel: ``(B, C, H, W) -> (B, 2C)``.

    Each channel c is turned into a distribution over the H x W positions by a softmax of
    ``features / temperature``; the output holds its expected x (column, -1 = left edge,
    +1 = right edge) in the first C entries and expected y (row, -1 = top, +1 = bottom) in
    the last C, so every coordinate lies in [-1, 1]. The temperature is learned (stored as
    its log, so it stays positive); f_enc's starts at 1.
    """

    def __init__(self, temperature: float = 1.0) -> None:
        super().__init__()
        self.log_temperature = nn.Parameter(torch.tensor(math.log(temperature)))

    @property
    def temperature(self) -> torch.Tensor:
        return self.log_temperature.exp()

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        b, c, h, w = features.shape
        logits = features.reshape(b, c, h * w) / self.temperature
        attention = F.softmax(logits, dim=-1).reshape(b, c, h, w)  # (B, C, H, W)
        xs = torch.linspace(-1.0, 1.0, w, dtype=features.dtype, device=features.device)
        ys = torch.linspace(-1.0, 1.0, h, dtype=features.dtype, device=features.device)
        x = (attention.sum(dim=2) * xs).sum(dim=-1)  # (B, C): marginal over columns
        y = (attention.sum(dim=3) * ys).sum(dim=-1)  # (B, C): marginal over rows
        return torch.cat([x, y], dim=-1)  # (B, 2C)


class ResNetEncoder(nn.Module):
    """f_enc for RGB frames: small ResNet -> spatial softmax keypoints -> MLP to z.

    Input ``(B, H, W, 3)`` HWC frames, uint8 or float, on the 0..255 scale of the env's
    images (a float frame is read like the uint8 frame it was cast from, so frames stored
    as float32 by old buffers encode exactly as their uint8 originals); the conversion to
    float in [0, 1] and to CHW happens here, so callers pass uint8 tensors straight from
    the replay buffer. Output ``(B, D)``.

    Architecture (``ModelConfig`` fields): a stem conv ``stem_kernel`` x ``stem_kernel``
    with stride ``stem_stride`` to ``conv_channels[0]`` channels (GroupNorm, ReLU), then one
    stage per entry of ``conv_channels`` of ``blocks_per_stage`` residual blocks, the first
    block of stage i with stride ``conv_strides[i]``; a spatial softmax over the last
    feature map gives 2 * ``conv_channels[-1]`` keypoint coordinates, and an MLP
    (``hidden_dim``, ``num_layers``) maps them to z of size
    ``latent_dim``.

    Sizing for CPU (defaults): stem 5x5 stride 4, stages of 16/32/32 channels with strides
    2/1/1, so 128x128 frames become 32x32 after the stem and 16x16 (32 channels, 64
    keypoint coordinates) at the spatial softmax; ~39k conv parameters (138k with the MLP).
    Measured with one torch thread on the development machine (a 2-core Xeon with AVX-512,
    shared with another job): forward + backward + Adam of this encoder on a batch of 64
    128x128 frames 60-75 ms; encoding one frame (what a planning decision pays) ~1 ms; a
    full overshooting update from pixels at B = 64, H = 9 ~100 ms (~620 sequences/s, vs.
    ~2500 on state vectors), see ``benchmarks/bench_pixels.py`` and
    ``results/bench/pixels.json``. Alternatives measured the same way: a stride-2 3x3 stem
    with stages 16/32/32 at strides 2/2/1 (the same 16x16 output, but the first stage at
    32x32) 150-170 ms, with the first stage at 64x64 ~350 ms (ResNet-18, reported at
    ~590 ms for a batch of 32, is far out of reach).
    """

    def __init__(self, obs_shape: tuple[int, ...], cfg: ModelConfig) -> None:
        super().__init__()
        cfg.check_obs_shape(obs_shape)
        channels = cfg.conv_channels
        self.stem = nn.Sequential(
            nn.Conv2d(3, channels[0], cfg.stem_kernel, cfg.stem_stride, cfg.stem_kernel // 2,
                      bias=False),
            _norm(channels[0]),
            nn.ReLU(inplace=True),
        )
        blocks: list[nn.Module] = []
        width = channels[0]
        for out, stride in zip(channels, cfg.conv_strides, strict=True):
            for i in range(cfg.blocks_per_stage):
                blocks.append(ResidualBlock(width, out, stride if i == 0 else 1))
                width = out
        self.blocks = nn.Sequential(*blocks)
        self.keypoints = SpatialSoftmax()
        self.head = mlp(2 * width, cfg.hidden_dim, cfg.latent_dim, cfg.num_layers)
        self.feature_size = cfg.feature_size(obs_shape[0], obs_shape[1])

    def features(self, obs: torch.Tensor) -> torch.Tensor:
        """The last ResNet feature map ``(B, C, H', W')`` of frames ``(B, H, W, 3)``."""
        # HWC -> CHW; .contiguous() because the permuted view is channels-last strided, a
        # layout whose oneDNN backward crashed on this CPU for some channel counts.
        x = obs.permute(0, 3, 1, 2).contiguous().to(torch.float32) / 255.0
        return self.blocks(self.stem(x))  # type: ignore[no-any-return]

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        lead = obs.shape[:-3]
        frames = obs.reshape(-1, *obs.shape[-3:])  # (B, H, W, 3)
        features = self.features(frames)  # (B, C, H', W')
        z = self.head(self.keypoints(features))  # (B, D)
        return z.reshape(*lead, -1)  # type: ignore[no-any-return]


#: encoder name -> constructor ``(obs_shape, cfg) -> module``.
ENCODER_BUILDERS: dict[str, Callable[[tuple[int, ...], ModelConfig], nn.Module]] = {
    "mlp": MLPEncoder,
    "resnet": ResNetEncoder,
}


def build_encoder(obs_shape: tuple[int, ...], cfg: ModelConfig) -> nn.Module:
    """The f_enc named by ``cfg.encoder`` for observations of ``obs_shape``."""
    if cfg.encoder not in ENCODER_BUILDERS:
        raise ModelConfigError(
            f"model.encoder={cfg.encoder!r} is unknown; allowed: {', '.join(ENCODERS)}"
        )
    return ENCODER_BUILDERS[cfg.encoder](obs_shape, cfg)
