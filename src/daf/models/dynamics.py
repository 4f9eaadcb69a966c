"""Latent transition models f_trans.

Both variants share one interface on a flat *dynamics state* tensor ``s`` so that the
planner and the loss treat them alike:

* ``initial(z) -> s`` builds the state at the start of a rollout from z_1 = f_enc(o_1);
* ``step(s, u) -> s'`` applies a skill (u = one-hot(pi) + masked theta);
* ``latent(s) -> z`` reads the latent z_t the heads f_A and f_pi look at.

For the MLP variant ``s = z`` and ``z_{t+1} = z_t + f_trans(z_t, u_t)``. For the recurrent
variant ``s = [h, z]``, ``h_{t+1} = GRU(h_t, [z_t, u_t])`` and ``z_{t+1} = f_dec(h_{t+1})``;
a rollout starts from ``h_1 = 0``.

``step`` also takes a *shared* state: ``s`` of one row against ``u`` of B rows (every
rollout of a planning decision leaves the same z_1). The recurrent variant then computes
W_hh h and the z-part of W_ih [z, u] once instead of B times, which is exact: the rows are
the ones the expanded state would give, up to float rounding.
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
        if s.shape[0] != u.shape[0]:  # a shared state (1, D)
            s = s.expand(u.shape[0], -1)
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
        if s.shape[0] != u.shape[0]:  # a shared state (1, Hd + D)
            h = self._shared_cell(h, z, u)
        else:
            h = self.cell(torch.cat([z, u], dim=-1), h)  # (B, Hd)
        return torch.cat([h, self.decoder(h)], dim=-1)  # (B, Hd + D)

    def _shared_cell(self, h: torch.Tensor, z: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        """``self.cell([z, u_b], h)`` for one shared (h, z) ``(1, .)`` and B skills ``u``:
        the GRU equations of :class:`torch.nn.GRUCell` with the shared products computed once."""
        d, c = z.shape[-1], self.cell
        gi = nn.functional.linear(u, c.weight_ih[:, d:]) + nn.functional.linear(
            z, c.weight_ih[:, :d], c.bias_ih)  # (B, 3 Hd)
        gh = nn.functional.linear(h, c.weight_hh, c.bias_hh)  # (1, 3 Hd)
        i_r, i_z, i_n = gi.chunk(3, dim=-1)
        h_r, h_z, h_n = gh.chunk(3, dim=-1)
        r = torch.sigmoid(i_r + h_r)
        update = torch.sigmoid(i_z + h_z)
        n = torch.tanh(i_n + r * h_n)
        return n + update * (h - n)  # (1 - update) * n + update * h, (B, Hd)

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        return s[..., self.rnn_dim :]  # (B, D)


Dynamics = MLPDynamics | RecurrentDynamics


def build_dynamics(cfg: ModelConfig, skill_dim: int) -> Dynamics:
    """The f_trans variant named by ``cfg.dynamics``."""
    if cfg.dynamics == "mlp":
        return MLPDynamics(cfg, skill_dim)
    return RecurrentDynamics(cfg, skill_dim)
