"""The multi-step (overshooting) objective of Algorithm 1.

For a batch of B windows of length H: z_1 = f_enc(o_1), then the dynamics is rolled H - 1
steps on the recorded skills. f_A is trained with BCE against a_1..a_H at every step and
f_pi by maximum likelihood on the skills executed at z_1..z_H.

Infeasible steps. An infeasible attempt leaves the world unchanged (a_t = 0), so the
rollout keeps the dynamics state across it: s_{t+1} = a_t f_trans(s_t, u_t) + (1 - a_t) s_t.
f_trans is thus only ever trained on executed skills, which is also what the planner needs:
a plan's score is the probability that *every* step is feasible, and conditioned on that
each latent step is an executed transition.

Observation reconstruction (beyond the paper; ``optim.reconstruction_weight``, 0 = the
paper). The paper removed PlaNet's observation model from both DAF and GC-PlaNet and left
adding it to future work. With a positive weight (and ``ModelConfig.obs_decoder``) a decoder
g predicts the observed state vector from every latent of the rollout, z_1 = f_enc(o_1) and
the imagined z_2..z_H, and the loss adds the squared error of g(z_h) against o_h, summed over
the state's entries (a Gaussian log-likelihood up to constants, as PlaNet's) and averaged
over valid steps. The target is the state: after a grasp of the hook the one-hot of
what is held, and the tool's height, differ between a grasp that holds and one that misses,
so f_trans is told at once which it was. The error is taken on the raw state entries, so
entries on large scales (bead counts of the Kitchen features) weigh more than positions.
With ``ModelConfig.decoder_target="state"`` the target is the env's state vector recorded
on every row instead of the observation: in an image run an asymmetric, privileged target
(the planner still reads pixels only), and the frames of every step are never gathered.

Goal labels of every step (beyond the paper; ``loop.goal_labels="every-step"``). Where the
windows carry, per step, whether each task's goal skill was afforded at that step's
observation (``batch.goals``, -1 where unknown), f_A of every task's goal skill is also
trained with BCE at every latent of the rollout, z_1 and the imagined z_2..z_H, against those
labels, averaged over the valid, known entries and added with weight 1. The planner asks
f_A about goal skills at every imagined position of a plan; without these labels it is only
told about them in the final states of episodes.

Proposal targets. f_pi is fitted only to skills that were feasible where they were
attempted (a_t = 1, including the recorded goal step), so it learns the distribution of
afforded skill choices given z, as the paper's "feasible discrete skill choices".

Parameter proposal (beyond the paper; ``ModelConfig.param_bins`` > 0). f_theta is fitted
on the same targets as f_pi, the afforded executed steps: the NLL of the bin of each of the
skill's parameter dimensions (:func:`param_proposal_loss`), averaged over those steps and
added to the loss. f_pi and f_theta together then give the distribution of
afforded skills (pi, theta) at z. Where every value of a parameter is afforded but only a
narrow window of it leads to the goal (stack: any place offset is feasible, and blue rests
on red only within about 1.5 cm of its centre), that distribution is uniform and the
proposal no help. With ``optim.param_goal_weight`` w > 0 (and the goal labels of every
step) the steps after which some task's goal skill became afforded weigh 1 + w (hindsight:
the executed parameters that reached a goal are proposed more often, as self-imitation
learning does).

GC-PlaNet (:func:`gc_planet_loss`). The baseline trains the same rollout with a reward
head instead of f_A. Its model is DAF's own (same f_enc, same deterministic recurrent or
MLP f_trans, same f_pi), with no observation model and no stochastic state, plus a reward
head r(z, g) conditioned on the task id g (:class:`~daf.models.heads.RewardHead`). On the
same windows, z_1 = f_enc(o_1) and z_2..z_H are rolled with f_trans on the recorded skills
(holding the state across infeasible attempts, as :func:`rollout_latents` does for DAF);
the loss is BCE on the predicted reward at every z_h plus the same f_pi likelihood. f_A is
not trained.

Reading rewards from the buffer. The env's reward is sparse: 1 on the step that reaches
the goal of the episode's task, and the env terminates there, so in the buffer the state
reached by that step is only ever observed in the goal step the training collector appends
after a success (the final observation, the task's goal skill, label a = 1). Following
PlaNet, the reward of a step is predicted from the state it leads to, r_t = r(z_{t+1}, g),
so the reward label of window position h is

    r_h = 1[pi_h = goal skill of the episode's task and a_h = 1]

i.e. 1 exactly at the latent the rollout predicts for the reached goal state, 0 at every
other step (a goal skill is only afforded in a goal state, and an episode stops as soon as
its goal holds, so no other row can match). Windows from buffers saved before rows carried
their task (task = -1) are left out of the reward loss.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
import torch
from torch.nn import functional as F

from daf.models.heads import ParamProposal
from daf.models.world_model import LatentModel, ObservationModel, RewardModel
from daf.training.buffer import Batch


@dataclass(frozen=True)
class TensorBatch:
    """A :class:`~daf.training.buffer.Batch` as torch tensors."""

    obs: torch.Tensor  # (B, *obs)
    skills: torch.Tensor  # (B, H) long
    params: torch.Tensor  # (B, H, P)
    feasible: torch.Tensor  # (B, H)
    mask: torch.Tensor  # (B, H)
    task: torch.Tensor | None = None  # (B,) long; needed by the GC-PlaNet reward loss only
    window_obs: torch.Tensor | None = None
    """``(B, H, *obs)``; needed by the reconstruction term of a decoder of the observation
    only."""
    goals: torch.Tensor | None = None
    """``(B, H, G)`` goal labels of every task at every step (-1: unknown); the goal-label
    term only."""
    states: torch.Tensor | None = None
    """``(B, H, S)`` the env's state vector at every step; the reconstruction term of a
    decoder of the state only."""
    probe_skills: torch.Tensor | None = None
    """``(B, H, Q)`` long skills of the affordance probes of every step; the probe term
    only, as are the two fields below."""
    probe_params: torch.Tensor | None = None
    """``(B, H, Q, P)``."""
    probe_labels: torch.Tensor | None = None
    """``(B, H, Q)`` (-1: no probe)."""

    @classmethod
    def from_batch(cls, batch: Batch, states: bool = True) -> TensorBatch:
        """``batch`` as tensors, sharing its memory: every field it carries, the state
        vectors only with ``states`` (what only a decoder of the state reads)."""

        def tensor(array: np.ndarray | None) -> torch.Tensor | None:
            return None if array is None else torch.from_numpy(array)

        return cls(
            obs=torch.from_numpy(batch.obs), skills=torch.from_numpy(batch.skills),
            params=torch.from_numpy(batch.params), feasible=torch.from_numpy(batch.feasible),
            mask=torch.from_numpy(batch.mask), task=torch.from_numpy(batch.task),
            window_obs=tensor(batch.window_obs), goals=tensor(batch.goals),
            states=tensor(batch.states) if states else None,
            probe_skills=tensor(batch.probe_skills), probe_params=tensor(batch.probe_params),
            probe_labels=tensor(batch.probe_labels))


@dataclass(frozen=True)
class LossTerms:
    """The total loss and its parts."""

    total: torch.Tensor
    affordance: torch.Tensor
    proposal: torch.Tensor
    accuracy: torch.Tensor
    """Fraction of valid steps whose affordance is predicted on the right side of 0.5."""
    reconstruction: torch.Tensor | None = None
    """The observation reconstruction term (None where its weight is 0)."""
    goal_labels: torch.Tensor | None = None
    """The goal-label term (None where the batch carries no goal labels)."""
    param_proposal: torch.Tensor | None = None
    """The f_theta NLL (None for a model without a parameter proposal)."""
    probe_labels: torch.Tensor | None = None
    """The affordance-probe term (None where the batch carries no probes)."""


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


def reconstruction_loss(
    model: ObservationModel, z: torch.Tensor, batch: TensorBatch
) -> torch.Tensor:
    """Squared error of the decoded g(z_1..z_H) against o_1..o_H (or, for a decoder of the
    state, ``model.decoder_target == "state"``, against the state vectors s_1..s_H),
    summed over the entries and averaged over valid steps."""
    of_state = model.decoder_target == "state"
    window = batch.states if of_state else batch.window_obs
    if window is None:
        name = "state vector (states)" if of_state else "observation (window_obs)"
        raise ValueError(f"the reconstruction term needs every window {name}")
    b, h, d = z.shape
    target = window.reshape(b * h, -1).to(z.dtype)
    err = model.decode_obs(z.reshape(b * h, d)).reshape(b * h, -1) - target
    per_step = (err ** 2).sum(dim=-1).reshape(b, h)
    return (per_step * batch.mask).sum() / batch.mask.sum().clamp(min=1.0)


def goal_label_loss(
    model: LatentModel, z: torch.Tensor, batch: TensorBatch, goal_skills: torch.Tensor
) -> torch.Tensor:
    """BCE of f_A of each task's goal skill ``goal_skills`` ``(G,)`` at every latent z_h
    against ``batch.goals`` ``(B, H, G)``, over valid steps and known (>= 0) labels. Goal
    skills take no parameters that matter: they are given the box centre (theta = 0)."""
    if batch.goals is None:
        raise ValueError("the goal-label term needs the goal labels of every step (goals)")
    b, h, d = z.shape
    g = int(goal_skills.shape[0])
    flat_z = z.reshape(b * h, d)
    # goal-major rows: every latent against goal 1, then goal 2, ...; a model that shares
    # first states reads the B H latents once for all G goals (as the planner's f_A call)
    if not getattr(model, "shares_first_state", False):
        flat_z = flat_z.repeat(g, 1)  # (G * B * H, D)
    skills = goal_skills.to(batch.skills.device).repeat_interleave(b * h)  # (G * B * H,)
    params = torch.zeros(g * b * h, batch.params.shape[-1], dtype=z.dtype, device=z.device)
    logits = model.affordance_logits(flat_z, skills, params).reshape(g, b, h).permute(1, 2, 0)
    labels = batch.goals.to(z.dtype)
    valid = batch.mask[..., None] * (labels >= 0).to(z.dtype)  # (B, H, G)
    bce = F.binary_cross_entropy_with_logits(logits, labels.clamp(min=0.0), reduction="none")
    return (bce * valid).sum() / valid.sum().clamp(min=1.0)


def probe_label_loss(model: LatentModel, z: torch.Tensor, batch: TensorBatch) -> torch.Tensor:
    """BCE of f_A of the affordance probes (``batch.probe_skills``, ``probe_params``) at
    every latent z_h against their labels ``batch.probe_labels`` ``(B, H, Q)``, over valid
    steps and made (>= 0) probes (``loop.affordance_probes``, beyond the paper)."""
    if batch.probe_skills is None or batch.probe_params is None or batch.probe_labels is None:
        raise ValueError("the probe term needs the affordance probes of every step")
    b, h, d = z.shape
    q = int(batch.probe_skills.shape[-1])
    flat_z = z[:, :, None, :].expand(b, h, q, d).reshape(b * h * q, d)
    logits = model.affordance_logits(
        flat_z, batch.probe_skills.reshape(-1), batch.probe_params.reshape(b * h * q, -1)
    ).reshape(b, h, q)
    labels = batch.probe_labels.to(z.dtype)
    valid = batch.mask[..., None] * (labels >= 0).to(z.dtype)  # (B, H, Q)
    bce = F.binary_cross_entropy_with_logits(logits, labels.clamp(min=0.0), reduction="none")
    return (bce * valid).sum() / valid.sum().clamp(min=1.0)


def goal_reaching_steps(batch: TensorBatch) -> torch.Tensor:
    """``(B, H)`` 1 where step h of a window made some task's goal skill afforded: its goal
    label was 0 at o_h and 1 at o_{h+1}, and o_{h+1} lies inside the window's episode (so
    does o_h then: a window's mask is a prefix). Unknown labels, -1, never count; the
    window's last step has no successor and never counts. Needs the goal labels of every
    step (``batch.goals``)."""
    if batch.goals is None:
        raise ValueError("the goal-reaching steps need the goal labels of every step (goals)")
    goals = batch.goals
    reached = torch.zeros_like(batch.mask)
    after = ((goals[:, :-1] == 0) & (goals[:, 1:] == 1)).any(dim=-1)  # (B, H - 1)
    reached[:, :-1] = after.to(reached.dtype) * batch.mask[:, 1:]
    return reached


def param_proposal_loss(model: LatentModel, flat_z: torch.Tensor, batch: TensorBatch,
                        target: torch.Tensor, goal_weight: float = 0.0) -> torch.Tensor:
    """NLL of f_theta ``(B * H, P, K)`` on the bins of the recorded parameters, summed over
    each skill's parameter dimensions (its ``param_mask``) and averaged over the steps of
    ``target`` ``(B, H)`` (the afforded executed ones). With ``goal_weight`` w > 0 the
    steps that made a task's goal afforded (:func:`goal_reaching_steps`) weigh 1 + w in
    that average, the others 1."""
    bins = int(getattr(model, "param_bins", 0))
    skills = batch.skills.reshape(-1)  # (B * H,)
    logits = model.param_logits(flat_z, skills)  # type: ignore[attr-defined]  # (B*H, P, K)
    index = ParamProposal.bin_of(batch.params.reshape(skills.shape[0], -1), bins)  # (B*H, P)
    nll = F.cross_entropy(logits.reshape(-1, bins).float(), index.reshape(-1),
                          reduction="none").reshape(index.shape)
    mask = model.param_mask[skills].to(nll.dtype)  # type: ignore[attr-defined]  # (B*H, P)
    per_step = (nll * mask).sum(dim=-1).reshape(target.shape)
    if goal_weight > 0:
        target = target * (1.0 + goal_weight * goal_reaching_steps(batch))
    return (per_step * target).sum() / target.sum().clamp(min=1.0)


def overshooting_loss(
    model: LatentModel, batch: TensorBatch, reconstruction_weight: float = 0.0,
    goal_skills: torch.Tensor | None = None, param_goal_weight: float = 0.0,
) -> LossTerms:
    """BCE on affordances at every step plus the f_pi NLL (and the f_theta NLL of a model
    with a parameter proposal, its goal-reaching steps weighted by ``param_goal_weight``;
    plus ``reconstruction_weight`` times :func:`reconstruction_loss` and, where the batch
    has goal labels and ``goal_skills`` names each task's goal skill,
    :func:`goal_label_loss`, and where it has affordance probes, :func:`probe_label_loss`,
    all beyond the paper)."""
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
    total = affordance + proposal
    param_term = None
    if getattr(model, "param_bins", 0):
        param_term = param_proposal_loss(model, flat_z, batch, target, param_goal_weight)
        total = total + param_term
    reconstruction = None
    if reconstruction_weight > 0:
        reconstruction = reconstruction_loss(cast(ObservationModel, model), z, batch)
        total = total + reconstruction_weight * reconstruction
    goal_term = None
    if batch.goals is not None and goal_skills is not None:
        goal_term = goal_label_loss(model, z, batch, goal_skills)
        total = total + goal_term
    probe_term = None
    if batch.probe_labels is not None:
        probe_term = probe_label_loss(model, z, batch)
        total = total + probe_term
    return LossTerms(
        total=total,
        affordance=affordance,
        proposal=proposal,
        accuracy=accuracy,
        reconstruction=reconstruction,
        goal_labels=goal_term,
        param_proposal=param_term,
        probe_labels=probe_term,
    )


@dataclass(frozen=True)
class RewardLossTerms:
    """The GC-PlaNet loss and its parts."""

    total: torch.Tensor
    reward: torch.Tensor
    """BCE of r(z_h, g) against the labels r_h, over valid steps."""
    proposal: torch.Tensor
    """f_pi NLL on executed skills (as for DAF)."""
    reward_at_goal: torch.Tensor
    """Mean predicted reward on the positive labels (NaN-free: 0 when a batch has none)."""
    reward_elsewhere: torch.Tensor
    """Mean predicted reward on the negative labels."""


def reward_targets(
    goal_skills: torch.Tensor, batch: TensorBatch
) -> tuple[torch.Tensor, torch.Tensor]:
    """Reward labels r_h ``(B, H)`` and the mask of steps that count ``(B, H)``."""
    if batch.task is None:
        raise ValueError("the GC-PlaNet reward loss needs the task of every window")
    task = batch.task  # (B,)
    known = (task >= 0).to(batch.mask.dtype)  # (B,)
    goal = goal_skills[task.clamp(min=0)]  # (B,)
    hit = (batch.skills == goal[:, None]) & (batch.feasible > 0.5)  # (B, H)
    # rows past the window's episode belong to the next one: never a label of this one
    return hit.to(batch.mask.dtype) * batch.mask, batch.mask * known[:, None]


def gc_planet_loss(model: RewardModel, batch: TensorBatch) -> RewardLossTerms:
    """Reward BCE at every rolled-out latent plus the f_pi NLL."""
    z = rollout_latents(model, batch)  # (B, H, D)
    b, h, d = z.shape
    flat_z = z.reshape(b * h, d)
    target, valid = reward_targets(model.goal_skills, batch)  # (B, H), (B, H)
    assert batch.task is not None
    task = batch.task.clamp(min=0)[:, None].expand(b, h).reshape(-1)  # (B * H,)
    logits = model.reward_logits(flat_z, task).reshape(b, h)
    bce = F.binary_cross_entropy_with_logits(logits, target, reduction="none")
    reward = (bce * valid).sum() / valid.sum().clamp(min=1.0)
    prob = torch.sigmoid(logits.detach())
    pos, neg = valid * target, valid * (1.0 - target)
    executed = batch.mask * batch.feasible  # (B, H)
    nll = F.cross_entropy(
        model.proposal_logits(flat_z), batch.skills.reshape(-1), reduction="none"
    ).reshape(b, h)
    proposal = (nll * executed).sum() / executed.sum().clamp(min=1.0)
    return RewardLossTerms(
        total=reward + proposal,
        reward=reward,
        proposal=proposal,
        reward_at_goal=(prob * pos).sum() / pos.sum().clamp(min=1.0),
        reward_elsewhere=(prob * neg).sum() / neg.sum().clamp(min=1.0),
    )
