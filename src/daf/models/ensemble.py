"""An ensemble of latent affordance models planned with as one (beyond the paper).

The planner ranks thousands of sampled plans by predicted completion and takes the best, so
it finds the plans on which the model errs optimistically (the winner's curse the
calibration diagram shows). Members trained apart disagree most where their data say least;
scoring each step by what the members agree on, the least of their affordances
(``combine="min"``) or their geometric mean (``"mean"``), ranks such plans down.

:class:`EnsembleModel` is a :class:`~daf.models.world_model.LatentModel`, so the planner
runs unchanged: the ensemble's latent and dynamics state are the members' concatenated,
f_A is the combination of the members' f_A, each at its own latent, and f_pi the mixture
of the members' proposals.

A model trained with dropout (``ModelConfig.dropout``) is itself an ensemble of the thinned
networks its masks pick: :func:`thinned_members` fixes M such masks, one per member, so that
one trained model can be planned with as an :class:`EnsembleModel` of M of them.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence

import torch
from torch import nn
from torch.nn import functional as F

from daf.models.config import ENSEMBLE_COMBINES, ModelConfig
from daf.models.world_model import DAFModel, LatentModel
from daf.skills.library import SkillLibrary


class EnsembleModel:
    """M latent models rolled out side by side; f_A combined per step by ``combine``.

    Any :class:`LatentModel` can be a member (for example the models of several training
    runs, loaded from their checkpoints); :class:`DAFEnsemble` is the trained one.
    """

    def __init__(self, members: Sequence[LatentModel], combine: str = "mean") -> None:
        if len(members) < 1:
            raise ValueError("an ensemble needs at least one member")
        if combine not in ENSEMBLE_COMBINES:
            raise ValueError(f"ensemble combine {combine!r} is unknown; allowed: "
                             f"{', '.join(ENSEMBLE_COMBINES)}")
        if len({m.num_skills for m in members}) != 1:
            raise ValueError("ensemble members must share one skill library "
                             f"(skill counts {[m.num_skills for m in members]})")
        self.members = tuple(members)
        self.combine = combine
        self.num_skills = members[0].num_skills
        self.shares_first_state = all(getattr(m, "shares_first_state", False) for m in members)
        self.task_proposal = all(getattr(m, "task_proposal", False) for m in members)
        bins = {int(getattr(m, "param_bins", 0)) for m in members}
        self.param_bins = bins.pop() if len(bins) == 1 else 0
        """K of the members' f_theta (0 if a member has none or they differ)."""
        self._latent_sizes: list[int] = []
        self._state_sizes: list[int] = []

    def _split(self, x: torch.Tensor, sizes: list[int]) -> tuple[torch.Tensor, ...]:
        """The members' parts of a concatenated latent or state (sizes learned from the
        first ``encode`` and ``initial``, which every rollout starts with)."""
        if not sizes:
            raise RuntimeError("EnsembleModel: encode() and initial() come first in a rollout")
        return torch.split(x, sizes, dim=-1)

    # ------------------------------------------------------------ LatentModel
    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        zs = [m.encode(obs) for m in self.members]
        self._latent_sizes = [z.shape[-1] for z in zs]
        return torch.cat(zs, dim=-1)

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        parts = self._split(z, self._latent_sizes)
        states = [m.initial(zm) for m, zm in zip(self.members, parts, strict=True)]
        self._state_sizes = [s.shape[-1] for s in states]
        return torch.cat(states, dim=-1)

    def transition(
        self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        parts = self._split(s, self._state_sizes)
        return torch.cat([m.transition(sm, skill, params)
                          for m, sm in zip(self.members, parts, strict=True)], dim=-1)

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        parts = self._split(s, self._state_sizes)
        return torch.cat([m.latent(sm) for m, sm in zip(self.members, parts, strict=True)], dim=-1)

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        """The members' f_A combined: the least logit (``min``), or the logit of the
        geometric mean of their probabilities (``mean``)."""
        parts = self._split(z, self._latent_sizes)
        logits = torch.stack([m.affordance_logits(zm, skill, params).float()
                              for m, zm in zip(self.members, parts, strict=True)])  # (M, B)
        if self.combine == "min":
            return logits.min(dim=0).values
        log_p = F.logsigmoid(logits).mean(dim=0)  # log of the geometric mean, <= 0
        # logit(p) = log p - log(1 - p); clamp keeps p = 1 finite
        return log_p - torch.log(-torch.expm1(log_p.clamp(max=-1e-7)))

    def proposal_logits(self, z: torch.Tensor, task: torch.Tensor | None = None) -> torch.Tensor:
        """log of the mixture of the members' f_pi (equal weights)."""
        parts = self._split(z, self._latent_sizes)
        logs = torch.stack([
            F.log_softmax((m.proposal_logits(zm) if task is None else
                           m.proposal_logits(zm, task)).float(), dim=-1)  # type: ignore[call-arg]
            for m, zm in zip(self.members, parts, strict=True)])  # (M, B, S)
        return torch.logsumexp(logs, dim=0) - math.log(len(self.members))


    def param_logits(self, z: torch.Tensor, skill: torch.Tensor) -> torch.Tensor:
        """log of the mixture of the members' f_theta per parameter dimension (equal
        weights): ``(B, P, K)``."""
        if not self.param_bins:
            raise RuntimeError("these ensemble members have no common parameter proposal "
                               "(ModelConfig.param_bins)")
        parts = self._split(z, self._latent_sizes)
        logs = torch.stack([F.log_softmax(m.param_logits(zm, skill).float(), dim=-1)  # type: ignore[attr-defined]
                            for m, zm in zip(self.members, parts, strict=True)])  # (M, B, P, K)
        return torch.logsumexp(logs, dim=0) - math.log(len(self.members))


class DAFEnsemble(nn.Module, EnsembleModel):
    """``ModelConfig.ensemble_size`` DAF models trained side by side (beyond the paper).

    Each member is a :class:`DAFModel` with its own initial weights; the training loop gives
    each its own minibatches and sums their losses (:meth:`member_models`), so with Adam the
    members learn exactly as if trained apart. Planning goes through
    :class:`EnsembleModel`.
    """

    def __init__(
        self, library: SkillLibrary, obs_shape: tuple[int, ...], cfg: ModelConfig,
        state_dim: int = 0,
    ) -> None:
        nn.Module.__init__(self)
        cfg.validate()
        self.cfg = cfg
        self.nets = nn.ModuleList(
            [DAFModel(library, obs_shape, cfg, state_dim) for _ in range(cfg.ensemble_size)])
        EnsembleModel.__init__(self, list(self.nets), cfg.ensemble_combine)  # type: ignore[arg-type]
        self.goal_skills = self.nets[0].goal_skills

    def member_models(self) -> list[DAFModel]:
        """The members, each a :class:`DAFModel` (what the loss trains one by one)."""
        return list(self.nets)  # type: ignore[arg-type]


def build_model(
    library: SkillLibrary, obs_shape: tuple[int, ...], cfg: ModelConfig, state_dim: int = 0
) -> DAFModel | DAFEnsemble:
    """The model a config asks for: one :class:`DAFModel`, or a :class:`DAFEnsemble` of
    ``cfg.ensemble_size`` members (``state_dim``: the env's state size, for a decoder of
    the state)."""
    if cfg.ensemble_size == 1:
        return DAFModel(library, obs_shape, cfg, state_dim)
    return DAFEnsemble(library, obs_shape, cfg, state_dim)


class FixedMask(nn.Module):
    """The dropout of one thinned network: the hidden units it keeps, fixed, scaled by
    1 / (1 - p) as in training (what :func:`thinned_members` puts in place of
    :class:`torch.nn.Dropout`)."""

    keep: torch.Tensor
    """``(width,)``: 0 for a dropped unit, 1 / (1 - p) for a kept one."""

    def __init__(self, keep: torch.Tensor) -> None:
        super().__init__()
        self.register_buffer("keep", keep)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.keep


def thinned_members(
    model: DAFModel, count: int, generator: torch.Generator
) -> list[DAFModel]:
    """``count`` copies of a model trained with dropout, each with one fixed mask per
    dropout layer drawn from ``generator`` (each unit kept with probability 1 - p): the
    thinned networks of Monte Carlo dropout as ensemble members, each deterministic and the
    same for every plan and step of a rollout. ``model`` itself is left as it is."""
    rate = model.cfg.dropout
    if rate == 0:
        raise ValueError("thinned members need a model trained with model.dropout > 0")
    if count < 1:
        raise ValueError(f"thinned members: count must be at least 1, got {count}")
    members = []
    for _ in range(count):
        member = copy.deepcopy(model)
        member.requires_grad_(False)
        member.eval()
        for seq in member.modules():
            if not isinstance(seq, nn.Sequential):
                continue
            for i, layer in enumerate(seq):
                if isinstance(layer, nn.Dropout):  # after Linear, ReLU (daf.models.mlp)
                    linear = seq[i - 2]
                    assert isinstance(linear, nn.Linear)
                    keep = torch.bernoulli(torch.full((linear.out_features,), 1.0 - rate),
                                           generator=generator)
                    seq[i] = FixedMask(keep / (1.0 - rate))
        members.append(member)
    return members
