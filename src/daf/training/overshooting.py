"""The multi-step (overshooting) objective of Algorithm 1.

For a batch of B windows of length H: z_1 = f_enc(o_1), then the dynamics is rolled H - 1
steps on the recorded skills. f_A is trained with BCE against a_1..a_H at every step and
f_pi by maximum likelihood on the skills executed at z_1..z_H.

Infeasible steps. An infeasible attempt leaves the world unchanged (a_t = 0), so the
rollout keeps the dynamics state across it: s_{t+1} = a_t f_trans(s_t, u_t) + (1 - a_t) s_t.
f_trans is thus only ever trained on executed skills, which is also what the planner needs:
a plan's score is the probability that *every* step is feasible, and conditioned on that
each latent step is an executed transition.

Proposal targets. f_pi is fitted only to skills that were feasible where they were
attempted (a_t = 1, including the recorded goal step), so it learns the distribution of
afforded skill choices given z, as the paper's "feasible discrete skill choices".
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch.nn import functional as F

from daf.models.world_model import LatentModel


@dataclass(frozen=True)
class TensorBatch:
    """A :class:`~daf.training.buffer.Batch` as torch tensors."""

    obs: torch.Tensor  # (B, *obs)
    skills: torch.Tensor  # (B, H) long
    params: torch.Tensor  # (B, H, P)
    feasible: torch.Tensor  # (B, H)
    mask: torch.Tensor  # (B, H)


@dataclass(frozen=True)
class LossTerms:
    """The total loss and its parts."""

    total: torch.Tensor
    affordance: torch.Tensor
    proposal: torch.Tensor
    accuracy: torch.Tensor
    """Fraction of valid steps whose affordance is predicted on the right side of 0.5."""


def rollout_latents(model: LatentModel, batch: TensorBatch) -> torch.Tensor:
    """z_1..z_H of every window ``(B, H, D)``, holding the state across infeasible steps."""
    s = model.initial(model.encode(batch.obs))  # (B, S_dyn)
    horizon = batch.skills.shape[1]
    latents = []
    for t in range(horizon):
        latents.append(model.latent(s))
        if t == horizon - 1:
            break
        s_next = model.transition(s, batch.skills[:, t], batch.params[:, t])
        a = batch.feasible[:, t : t + 1]  # (B, 1)
        s = a * s_next + (1.0 - a) * s
    return torch.stack(latents, dim=1)  # (B, H, D)


def overshooting_loss(
    model: LatentModel, batch: TensorBatch, proposal_weight: float = 1.0
) -> LossTerms:
    """BCE on affordances at every step plus ``proposal_weight`` times the f_pi NLL."""
    z = rollout_latents(model, batch)  # (B, H, D)
    b, h, d = z.shape
    flat_z = z.reshape(b * h, d)
    logits = model.affordance_logits(
        flat_z, batch.skills.reshape(-1), batch.params.reshape(b * h, -1)
    ).reshape(b, h)
    mask = batch.mask
    n_valid = mask.sum().clamp(min=1.0)
    bce = F.binary_cross_entropy_with_logits(logits, batch.feasible, reduction="none")
    affordance = (bce * mask).sum() / n_valid
    accuracy = (((logits > 0).float() == batch.feasible).float() * mask).sum() / n_valid
    target = mask * batch.feasible  # (B, H): executed skills only
    nll = F.cross_entropy(
        model.proposal_logits(flat_z), batch.skills.reshape(-1), reduction="none"
    ).reshape(b, h)
    proposal = (nll * target).sum() / target.sum().clamp(min=1.0)
    return LossTerms(
        total=affordance + proposal_weight * proposal,
        affordance=affordance,
        proposal=proposal,
        accuracy=accuracy,
    )
