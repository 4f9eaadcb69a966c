"""Heads on the latent z: affordance f_A, skill proposal f_pi, parameter proposal f_theta
(beyond the paper), task reward (GC-PlaNet)."""

from __future__ import annotations

import torch
from torch import nn

from daf.models.config import ModelConfig
from daf.models.mlp import mlp


class AffordanceHead(nn.Module):
    """f_A: the logit of P(a = 1 | z, pi, theta), i.e. that z affords the skill (pi, theta)."""

    def __init__(self, cfg: ModelConfig, skill_dim: int) -> None:
        super().__init__()
        self.net = mlp(cfg.latent_dim + skill_dim, cfg.hidden_dim, 1, cfg.num_layers)

    def forward(self, z: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        """Logits ``(B,)`` for skills u ``(B, .)`` and z ``(B, D)``, or z ``(M, D)`` with
        B = k M, read as z repeated k times (``torch.cat([z] * k)``): one shared z (M = 1)
        against every plan, or each plan's z against its sampled skill and the goal skill
        (k = 2). z's part of the first layer is then computed once per row of z."""
        m, b = z.shape[0], u.shape[0]
        if m == b:
            return self.net(torch.cat([z, u], dim=-1)).squeeze(-1)  # (B,)
        if b % m:
            raise ValueError(f"f_A got {m} rows of z for {b} skills; B must be a multiple of M")
        first, d = self.net[0], z.shape[-1]
        assert isinstance(first, nn.Linear)
        zpart = nn.functional.linear(z, first.weight[:, :d], first.bias)  # (M, hidden)
        upart = nn.functional.linear(u, first.weight[:, d:])  # (B, hidden)
        x = (upart.view(b // m, m, -1) + zpart).view(b, -1)
        return self.net[1:](x).squeeze(-1)  # type: ignore[no-any-return]


class SkillProposal(nn.Module):
    """f_pi: logits of a categorical distribution over the discrete skills pi given z."""

    def __init__(self, cfg: ModelConfig, num_skills: int) -> None:
        super().__init__()
        self.net = mlp(cfg.latent_dim, cfg.hidden_dim, num_skills, cfg.num_layers)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        """Logits ``(B, S)`` for z ``(B, D)``."""
        return self.net(z)  # type: ignore[no-any-return]


class ParamProposal(nn.Module):
    """f_theta: logits ``(B, P, K)`` of a categorical over K equal bins of [-1, 1] for each
    of the P parameter dimensions of skill pi at z (``ModelConfig.param_bins`` = K),
    factorised over the dimensions: theta_p ~ Cat(softmax(logits[:, p])) then uniform
    within the bin."""

    def __init__(self, cfg: ModelConfig, num_skills: int, max_params: int) -> None:
        super().__init__()
        self.num_skills = num_skills
        self.max_params = max_params
        self.bins = cfg.param_bins
        self.net = mlp(cfg.latent_dim + num_skills, cfg.hidden_dim, max_params * self.bins,
                       cfg.num_layers)

    def forward(self, z: torch.Tensor, skill: torch.Tensor) -> torch.Tensor:
        """Logits ``(B, P, K)`` for skills ``(B,)`` at z ``(B, D)`` (or one shared row
        ``(1, D)``)."""
        one_hot = nn.functional.one_hot(skill, self.num_skills).to(z.dtype)  # (B, S)
        z = z.expand(skill.shape[0], -1)
        out = self.net(torch.cat([z, one_hot], dim=-1))
        return out.view(skill.shape[0], self.max_params, self.bins)  # type: ignore[no-any-return]

    @staticmethod
    def bin_of(params: torch.Tensor, bins: int) -> torch.Tensor:
        """The bin index ``(..., P)`` of normalised parameters in [-1, 1]."""
        return ((params + 1.0) * (bins / 2.0)).long().clamp(0, bins - 1)


class RewardHead(nn.Module):
    """Task-conditioned reward logit r(z, g) for the GC-PlaNet baseline (not used by DAF)."""

    def __init__(self, cfg: ModelConfig, num_tasks: int) -> None:
        super().__init__()
        self.num_tasks = num_tasks
        self.net = mlp(cfg.latent_dim + num_tasks, cfg.hidden_dim, 1, cfg.num_layers)

    def forward(self, z: torch.Tensor, task: torch.Tensor) -> torch.Tensor:
        g = nn.functional.one_hot(task, self.num_tasks).to(z.dtype)  # (B, G)
        return self.net(torch.cat([z, g], dim=-1)).squeeze(-1)  # (B,)
