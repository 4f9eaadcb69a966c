"""The latent affordance model: f_enc, f_trans, f_A, f_pi behind one interface.

Skills enter every network as ``u = [one_hot(pi), theta * mask(pi)]`` of size S + P (S
discrete skills, P = ``max_params``), with theta normalised to ``[-1, 1]`` and masked by the
skill's parameter mask so unused entries never carry information.

:class:`LatentModel` is the interface the planner and the training loss rely on; the
learned :class:`DAFModel` is one implementation, a hand-written oracle model in the tests
is another.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import torch
from torch import nn

from daf.models.config import ModelConfig
from daf.models.dynamics import build_dynamics
from daf.models.encoder import build_encoder
from daf.models.errors import ModelConfigError
from daf.models.heads import AffordanceHead, ParamProposal, RewardHead, SkillProposal
from daf.models.mlp import mlp
from daf.skills.library import SkillLibrary


class LatentModel(Protocol):
    """What planning and training need from a latent affordance model."""

    num_skills: int

    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        """z = f_enc(o): ``(B, *obs_shape) -> (B, D)``."""
        ...

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        """Dynamics state at the start of a rollout from z_1: ``(B, D) -> (B, S_dyn)``."""
        ...

    def transition(
        self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        """f_trans applied to skills ``(B,)`` with params ``(B, P)``: next state ``(B, S_dyn)``."""
        ...

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        """The latent z ``(B, D)`` of a dynamics state."""
        ...

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        """f_A logits ``(B,)`` that z affords (pi, theta)."""
        ...

    def proposal_logits(self, z: torch.Tensor) -> torch.Tensor:
        """f_pi logits ``(B, S)`` over the discrete skills."""
        ...


class ObservationModel(LatentModel, Protocol):
    """A latent model with an observation decoder (what the reconstruction term trains)."""

    decoder_target: str
    """What g predicts: "obs" (the observation) or "state" (the env's state vector)."""

    def decode_obs(self, z: torch.Tensor) -> torch.Tensor:
        """o_hat = g(z): ``(B, D) -> (B, *obs_shape)``, or ``(B, state_dim)`` for a decoder
        of the state."""
        ...


class RewardModel(LatentModel, Protocol):
    """A latent model with a task-conditioned reward head (what GC-PlaNet plans with)."""

    goal_skills: torch.Tensor
    """``(G,)`` the goal skill of each task of the library."""

    def reward_logits(self, z: torch.Tensor, task: torch.Tensor) -> torch.Tensor:
        """Logits ``(B,)`` of r(z, g) = P(z is a goal state of task g), tasks ``(B,)``."""
        ...


class DAFModel(nn.Module):
    """The learned model of Deep Affordance Foresight for one skill library."""

    shares_first_state = True
    """``transition`` and ``affordance_logits`` accept one shared state or latent row
    against B skills (what every plan of a decision starts from) and compute its share once,
    and ``affordance_logits`` also takes M latents against k M skills (z repeated k times:
    the planner scores each plan's sampled skill and the goal skill at one z); the planner
    uses this where a model sets it (a :class:`LatentModel` need not)."""

    def __init__(
        self, library: SkillLibrary, obs_shape: tuple[int, ...], cfg: ModelConfig,
        state_dim: int = 0,
    ) -> None:
        """``state_dim``: length of the env's state vector, what a decoder with
        ``cfg.decoder_target="state"`` predicts (unused otherwise)."""
        super().__init__()
        cfg.validate()
        self.cfg = cfg
        self.num_skills = library.num_skills
        self.max_params = library.max_params
        skill_dim = self.num_skills + self.max_params
        self.register_buffer("param_mask", torch.from_numpy(library.param_mask()))  # (S, P)
        self.encoder = build_encoder(obs_shape, cfg)
        self.dynamics = build_dynamics(cfg, skill_dim)
        self.affordance = AffordanceHead(cfg, skill_dim)
        self.proposal = SkillProposal(cfg, self.num_skills)
        self.reward = RewardHead(cfg, len(library.tasks)) if cfg.reward_head else None
        self.param_bins = cfg.param_bins
        """K bins per parameter dimension of f_theta (0: the model has no f_theta)."""
        self.param_proposal = (ParamProposal(cfg, self.num_skills, self.max_params)
                               if cfg.param_bins else None)
        self.obs_shape = tuple(obs_shape)
        self.decoder_target = cfg.decoder_target
        self.decode_shape = self._decode_shape(cfg, state_dim)
        self.decoder = (mlp(cfg.latent_dim, cfg.hidden_dim, int(np.prod(self.decode_shape)),
                            cfg.num_layers) if cfg.obs_decoder else None)
        # not a registered buffer: state dicts of models saved before it existed still load
        self.goal_skills = torch.tensor([library.goal_skill(t) for t in library.tasks])  # (G,)

    def _decode_shape(self, cfg: ModelConfig, state_dim: int) -> tuple[int, ...]:
        if cfg.decoder_target == "obs":
            return self.obs_shape
        if cfg.obs_decoder and (isinstance(state_dim, bool) or not isinstance(state_dim, int)
                                or state_dim < 1):
            raise ModelConfigError(
                f"model.decoder_target='state' needs the env's state size, a positive int; "
                f"got state_dim={state_dim!r}")
        return (state_dim,)

    def skill_vector(self, skill: torch.Tensor, params: torch.Tensor) -> torch.Tensor:
        """u = [one_hot(pi), theta * mask(pi)]: ``(B,), (B, P) -> (B, S + P)``."""
        one_hot = nn.functional.one_hot(skill, self.num_skills).to(params.dtype)  # (B, S)
        mask: torch.Tensor = self.param_mask[skill]  # type: ignore[index]  # (B, P)
        return torch.cat([one_hot, params * mask], dim=-1)

    # ------------------------------------------------------------ LatentModel
    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        return self.encoder(obs)  # type: ignore[no-any-return]  # (B, D)

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        return self.dynamics.initial(z)

    def transition(
        self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        return self.dynamics.step(s, self.skill_vector(skill, params))

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        return self.dynamics.latent(s)

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        return self.affordance(z, self.skill_vector(skill, params))  # type: ignore[no-any-return]

    def proposal_logits(self, z: torch.Tensor) -> torch.Tensor:
        return self.proposal(z)  # type: ignore[no-any-return]

    def param_logits(self, z: torch.Tensor, skill: torch.Tensor) -> torch.Tensor:
        """f_theta logits ``(B, P, K)`` over the K bins of each parameter dimension of
        skills ``(B,)`` at z ``(B, D)`` or ``(1, D)``; only for models built with
        ``param_bins > 0``."""
        if self.param_proposal is None:
            raise RuntimeError("this model has no parameter proposal (ModelConfig.param_bins=0)")
        return self.param_proposal(z, skill)  # type: ignore[no-any-return]

    # ------------------------------------------------------- ObservationModel
    def decode_obs(self, z: torch.Tensor) -> torch.Tensor:
        """o_hat = g(z) ``(B, *decode_shape)`` (the observation's shape, or ``(state_dim,)``
        with ``decoder_target="state"``); only for models built with ``obs_decoder=True``."""
        if self.decoder is None:
            raise RuntimeError("this model has no observation decoder "
                               "(ModelConfig.obs_decoder=False)")
        out: torch.Tensor = self.decoder(z)
        return out.reshape(z.shape[0], *self.decode_shape)

    # ------------------------------------------------------------ RewardModel
    def reward_logits(self, z: torch.Tensor, task: torch.Tensor) -> torch.Tensor:
        """r(z, g) logits ``(B,)``; only for models built with ``reward_head=True``."""
        if self.reward is None:
            raise RuntimeError("this model has no reward head (ModelConfig.reward_head=False)")
        return self.reward(z, task)  # type: ignore[no-any-return]


def build_model(
    library: SkillLibrary, obs_shape: tuple[int, ...], cfg: ModelConfig, state_dim: int = 0
) -> DAFModel:
    """The model a config asks for (``state_dim``: the env's state size, for a decoder of
    the state)."""
    return DAFModel(library, obs_shape, cfg, state_dim)


def obs_array(obs: dict[str, object]) -> np.ndarray:
    """The observation array the encoder reads: ``obs["state"]`` or else ``obs["image"]``."""
    key = "state" if "state" in obs else "image"
    return np.asarray(obs[key])


def obs_tensor(obs: np.ndarray | torch.Tensor) -> torch.Tensor:
    """Observations as the tensor f_enc reads: uint8 frames stay uint8 (the image encoder
    scales them itself, so no 4x larger float32 copy is made), anything else is float32."""
    if isinstance(obs, torch.Tensor):
        return obs if obs.dtype == torch.uint8 else obs.to(torch.float32)
    arr = np.asarray(obs)
    if arr.dtype == np.uint8:
        return torch.as_tensor(arr)
    return torch.as_tensor(arr, dtype=torch.float32)
