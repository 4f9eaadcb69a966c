"""Latent transition models f_trans.

Both variants share one interface on a flat *dynamics state* tensor ``s`` so that the
planner and the loss treat them alike:

* ``initial(z) -> s`` builds the state at the start of a rollout from z_1 = f_enc(o_1);
* ``step(s, u) -> s'`` applies a skill (u = one-hot(pi) + masked theta);
* ``latent(s) -> z`` reads the latent z_t the heads f_A and f_pi look at.

For the MLP variant ``s = z`` and ``z_{t+1} = z_t + f_trans(z_t, u_t)``. For the recurrent
variant ``s = [h, z]``, ``h_{t+1} = GRU(h_t, [z_t, u_t])`` and ``z_{t+1} = f_dec(h_{t+1})``;
a rollout starts from ``h_1 = 0``.
"""

from __future__ import annotations

import torch
from torch import nn

from daf.models.config import ModelConfig
from daf.models.mlp import mlp


class MLPDynamics(nn.Module):
    """f_trans as a residual MLP: z_{t+1} = z_t + f(z_t, pi_t, theta_t)."""

    def __init__(self, cfg: ModelConfig, skill_dim: int) -> None:
        super().__init__()
        self.latent_dim = cfg.latent_dim
        self.state_dim = cfg.latent_dim
        self.net = mlp(cfg.latent_dim + skill_dim, cfg.hidden_dim, cfg.latent_dim, cfg.num_layers)

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        return z  # (B, D)

    def step(self, s: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        return s + self.net(torch.cat([s, u], dim=-1))  # (B, D)

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        return s  # (B, D)


class RecurrentDynamics(nn.Module):
    """f_trans as a GRU cell h_{t+1} = f(h_t, z_t, pi_t, theta_t) with z_{t+1} = f_dec(h_{t+1})."""

    def __init__(self, cfg: ModelConfig, skill_dim: int) -> None:
        super().__init__()
        self.latent_dim = cfg.latent_dim
        self.rnn_dim = cfg.rnn_dim
        self.state_dim = cfg.rnn_dim + cfg.latent_dim
        self.cell = nn.GRUCell(cfg.latent_dim + skill_dim, cfg.rnn_dim)
        self.decoder = mlp(cfg.rnn_dim, cfg.hidden_dim, cfg.latent_dim, cfg.num_layers - 1)

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        h = z.new_zeros(z.shape[:-1] + (self.rnn_dim,))  # (B, Hd)
        return torch.cat([h, z], dim=-1)  # (B, Hd + D)

    def step(self, s: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        h, z = s[..., : self.rnn_dim], s[..., self.rnn_dim :]
        h = self.cell(torch.cat([z, u], dim=-1), h)  # (B, Hd)
        return torch.cat([h, self.decoder(h)], dim=-1)  # (B, Hd + D)

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        return s[..., self.rnn_dim :]  # (B, D)


Dynamics = MLPDynamics | RecurrentDynamics


def build_dynamics(cfg: ModelConfig, skill_dim: int) -> Dynamics:
    """The f_trans variant named by ``cfg.dynamics``."""
    if cfg.dynamics == "mlp":
        return MLPDynamics(cfg, skill_dim)
    return RecurrentDynamics(cfg, skill_dim)
