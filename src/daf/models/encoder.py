"""Observation encoders f_enc: z_t = f_enc(o_t)."""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch import nn

from daf.models.config import ENCODERS, ModelConfig
from daf.models.errors import ModelConfigError
from daf.models.mlp import mlp


class MLPEncoder(nn.Module):
    """f_enc for low-dimensional state vectors: an MLP from ``(B, obs_dim)`` to ``(B, D)``."""

    def __init__(self, obs_shape: tuple[int, ...], cfg: ModelConfig) -> None:
        super().__init__()
        if len(obs_shape) != 1:
            raise ModelConfigError(
                f"model.encoder='mlp' needs a state vector observation, got shape {obs_shape}"
            )
        self.net = mlp(obs_shape[0], cfg.hidden_dim, cfg.latent_dim, cfg.num_layers)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)  # type: ignore[no-any-return]  # (B, D)


#: encoder name -> constructor ``(obs_shape, cfg) -> module``; an image encoder adds a row.
ENCODER_BUILDERS: dict[str, Callable[[tuple[int, ...], ModelConfig], nn.Module]] = {
    "mlp": MLPEncoder,
}


def build_encoder(obs_shape: tuple[int, ...], cfg: ModelConfig) -> nn.Module:
    """The f_enc named by ``cfg.encoder`` for observations of ``obs_shape``."""
    if cfg.encoder not in ENCODER_BUILDERS:
        raise ModelConfigError(
            f"model.encoder={cfg.encoder!r} is unknown; allowed: {', '.join(ENCODERS)}"
        )
    return ENCODER_BUILDERS[cfg.encoder](obs_shape, cfg)
