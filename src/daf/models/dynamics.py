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
rollout of a planning decision leaves the same z_1). Where no gradient is recorded
(planning) the recurrent step runs the GRU equations itself, biases folded and gates in
place, and computes W_hh h and the z-part of W_ih [z, u] of a shared state once instead of
B times; the rows are the ones the expanded state would give, up to float rounding. With
gradients (training) it expands a shared state and autograds through
:class:`torch.nn.GRUCell` (the same values up to float rounding, tested).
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
        self.net = mlp(cfg.latent_dim + skill_dim, cfg.hidden_dim, cfg.latent_dim,
                       cfg.num_layers)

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
        self.decoder = mlp(cfg.rnn_dim, cfg.hidden_dim, cfg.latent_dim,
                           cfg.num_layers - 1)

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        h = z.new_zeros(z.shape[:-1] + (self.rnn_dim,))  # (B, Hd)
        return torch.cat([h, z], dim=-1)  # (B, Hd + D)

    def step(self, s: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        h, z = s[..., : self.rnn_dim], s[..., self.rnn_dim :]
        if torch.is_grad_enabled():  # training: autograd through nn.GRUCell
            b = u.shape[0]
            h = self.cell(torch.cat([z.expand(b, -1), u], dim=-1), h.expand(b, -1))
        else:
            h = self._cell_no_grad(h, z, u)  # (B, Hd)
        return torch.cat([h, self.decoder(h)], dim=-1)  # (B, Hd + D)

    def _cell_no_grad(self, h: torch.Tensor, z: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        """``self.cell([z, u], h)`` where no gradient is recorded (planning): the GRU
        equations of :class:`torch.nn.GRUCell` from bias-free products, with the biases
        folded into the gates (b_ih + b_hh once for r and z) and the gates computed in
        place, which saves two (B, 3 Hd) bias copies and as many buffers per step. A shared
        (h, z) ``(1, .)`` against B skills ``u`` computes W_hh h and the z-part of
        W_ih [z, u] once."""
        c, d, k = self.cell, z.shape[-1], self.rnn_dim
        if z.shape[0] == u.shape[0]:
            gi = torch.mm(torch.cat([z, u], dim=-1), c.weight_ih.t())  # (B, 3 Hd)
        else:  # a shared state: the z-part broadcast over the B skills
            gi = torch.mm(u, c.weight_ih[:, d:].t()).add_(torch.mm(z, c.weight_ih[:, :d].t()))
        gh = torch.mm(h, c.weight_hh.t())  # (B or 1, 3 Hd)
        b_ih, b_hh = c.bias_ih, c.bias_hh
        rz = (gi[:, : 2 * k] + gh[:, : 2 * k]).add_(b_ih[: 2 * k] + b_hh[: 2 * k]).sigmoid_()
        r, update = rz[:, :k], rz[:, k:]
        n = (r * (gh[:, 2 * k :] + b_hh[2 * k :])).add_(gi[:, 2 * k :]).add_(b_ih[2 * k :])
        n = n.tanh_()
        return n.add_(update * (h - n))  # (1 - update) * n + update * h

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        return s[..., self.rnn_dim :]  # (B, D)


Dynamics = MLPDynamics | RecurrentDynamics


def build_dynamics(cfg: ModelConfig, skill_dim: int) -> Dynamics:
    """The f_trans variant named by ``cfg.dynamics``."""
    if cfg.dynamics == "mlp":
        return MLPDynamics(cfg, skill_dim)
    return RecurrentDynamics(cfg, skill_dim)
