"""Typed configuration of the learned models f_enc, f_trans, f_A, f_pi."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from daf.models.errors import ModelConfigError

ENCODERS = ("mlp",)
DYNAMICS = ("recurrent", "mlp")


@dataclass(frozen=True)
class ModelConfig:
    """Sizes and variants of the latent affordance model."""

    encoder: Literal["mlp"] = "mlp"
    """Observation encoder f_enc: "mlp" for state vectors (an image encoder plugs in here)."""
    latent_dim: int = 64
    """Size D of the latent state z."""
    hidden_dim: int = 256
    """Width of every hidden layer of f_enc, f_trans, f_A and f_pi."""
    num_layers: int = 2
    """Hidden layers per MLP."""
    dynamics: Literal["recurrent", "mlp"] = "recurrent"
    """f_trans: "recurrent" (GRU h_{t+1} = f(h_t, z_t, pi_t, theta_t), z = f_dec(h); the
    paper's default) or "mlp" (z_{t+1} = f(z_t, pi_t, theta_t))."""
    rnn_dim: int = 256
    """Size of the recurrent state h (recurrent dynamics only)."""
    reward_head: bool = False
    """Also build a task-conditioned reward head (for the GC-PlaNet baseline; unused by DAF)."""

    def validate(self) -> None:
        """Raise :class:`ModelConfigError` naming the first bad field."""
        if self.encoder not in ENCODERS:
            raise ModelConfigError(
                f"model.encoder={self.encoder!r} is unknown; allowed: {', '.join(ENCODERS)}"
            )
        if self.dynamics not in DYNAMICS:
            raise ModelConfigError(
                f"model.dynamics={self.dynamics!r} is unknown; allowed: {', '.join(DYNAMICS)}"
            )
        for name in ("latent_dim", "hidden_dim", "num_layers", "rnn_dim"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ModelConfigError(f"model.{name} must be a positive int, got {value!r}")
