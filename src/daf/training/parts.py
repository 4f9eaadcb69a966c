"""The parts Algorithm 1 works with, built in one place from a config and an env.

:func:`build` makes the model (f_enc, f_trans, f_A, f_pi and, where configured, f_theta and
the decoder), its optimizer, the replay buffer D, the random generators, the archive of
archive starts, the collector and the planner, in a fixed order (so that a run repeats
bit for bit). :func:`training_policy` assembles the policy a collection runs: the seed
policy, or the planner with its exploration; :func:`minibatch` and :func:`objective` are
one update's data and loss. :mod:`daf.training.loop` hands these to Algorithm 1.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import torch

from daf.envs.base import SkillEnv
from daf.models.world_model import DAFModel, build_model
from daf.planning.explore import AffordanceExplorer, FeasibleWalk, SteppingStones
from daf.planning.methods import make_planner
from daf.planning.policy import EpsilonExplore, Planner, PlannerPolicy, Policy, RandomSkillPolicy
from daf.skills.library import SkillLibrary
from daf.training.archive import CellArchive
from daf.training.augment import random_shift
from daf.training.buffer import Batch, ReplayBuffer
from daf.training.collector import Collector, SerialCollector
from daf.training.config import ConfigError, RunConfig
from daf.training.envs import obs_shape, skeleton_lengths
from daf.training.evaluate import task_members
from daf.training.overshooting import TensorBatch, gc_planet_loss, overshooting_loss
from daf.training.validation import check_horizon


@dataclass
class Parts:
    """Everything one run trains, collects and plans with."""

    cfg: RunConfig
    env: SkillEnv
    tasks: tuple[str, ...]
    """The library tasks the run trains on (``cfg.env.task`` or its members)."""
    obs_shape: tuple[int, ...]
    state_dim: int
    model: DAFModel
    optimizer: torch.optim.Optimizer
    buffer: ReplayBuffer
    rng: np.random.Generator
    """numpy generator of the run: training seeds, exploration, minibatches."""
    planner_gen: torch.Generator
    """torch generator of the planner's and the affordance explorer's draws."""
    archive: CellArchive | None
    collector: Collector
    planner: Planner

    @property
    def library(self) -> SkillLibrary:
        return self.env.library


def decodes_state(cfg: RunConfig) -> bool:
    """Whether the rows carry the env's state vector, the target of a decoder of the state
    (``model.decoder_target="state"``)."""
    return cfg.model.obs_decoder and cfg.model.decoder_target == "state"


def build(cfg: RunConfig, env: SkillEnv, collector: Collector | None = None) -> Parts:
    """The parts of a fresh run of ``cfg`` in ``env`` (``cfg`` already validated);
    ``collector`` replaces the default :class:`SerialCollector`."""
    check_horizon(cfg, skeleton_lengths(env, cfg.env.task))
    tasks = task_members(env, cfg.env.task)
    library, shape = env.library, obs_shape(env)
    if cfg.optim.augment_shift and len(shape) != 3:
        raise ConfigError(f"optim.augment_shift applies to image observations; this env's "
                          f"observations have shape {shape}")
    with torch.random.fork_rng():
        torch.manual_seed(cfg.seed)
        model = build_model(library, shape, cfg.model, env.state_dim)
    model.eval()  # planning mode; an update trains, then sets it back
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.optim.lr)
    buffer = ReplayBuffer(
        shape, library.max_params, cfg.loop.buffer_capacity,
        num_tasks=len(library.tasks) if cfg.loop.goal_labels == "every-step" else 0,
        state_dim=env.state_dim if decodes_state(cfg) else 0,
        num_probes=cfg.loop.affordance_probes)
    rng = np.random.default_rng(cfg.seed)
    planner_gen = torch.Generator().manual_seed(cfg.seed)
    archive = _archive(cfg, env)
    collector = collector or SerialCollector(
        env, goal_labels=cfg.loop.goal_labels, archive=archive,
        record_states=decodes_state(cfg), affordance_probes=cfg.loop.affordance_probes)
    planner = make_planner(cfg.method, model, library, cfg.planner)
    return Parts(cfg, env, tasks, shape, env.state_dim, model, optimizer, buffer, rng,
                 planner_gen, archive, collector, planner)


def _archive(cfg: RunConfig, env: SkillEnv) -> CellArchive | None:
    """The archive of ``loop.archive_prob`` (None when off)."""
    if cfg.loop.archive_prob == 0:
        return None
    if type(env).exploration_cell is SkillEnv.exploration_cell:
        raise ConfigError(f"loop.archive_prob > 0 needs exploration cells, which "
                          f"{type(env).__name__} does not define")
    return CellArchive(cfg.loop.archive_prob)


def _explorer(p: Parts, name: str) -> Policy:
    """The exploratory policy ``name``: "feasible-walk" (random skills the env's checker
    finds feasible) or "affordance" (a random skill with the theta f_A likes)."""
    if name == "feasible-walk":
        return FeasibleWalk(p.library, p.rng, p.collector.is_feasible,
                            tries=p.cfg.loop.walk_tries)
    return AffordanceExplorer(p.model, p.library, p.planner_gen,
                              selection=p.cfg.loop.explore_params)


def training_policy(p: Parts, seeding: bool) -> tuple[Policy, list[Any]]:
    """The policy of a collection and the parts of it that report stats (``stats()``):
    for the seed episodes the seed policy; else the planner's greedy choice (in front of
    plannable goals, stepping stones where configured), with a share ``explore_epsilon``
    of the steps, and the unsure ones, taken by the explorer."""
    loop = p.cfg.loop
    if seeding:
        if loop.seed_policy == "feasible-walk":
            return _explorer(p, "feasible-walk"), []
        return RandomSkillPolicy(p.library, p.rng), []
    explore = _explorer(p, loop.explorer)
    unsure_explore = (explore if loop.unsure_explorer in ("", loop.explorer)
                      else _explorer(p, loop.unsure_explorer))
    act: Policy = PlannerPolicy(p.planner, p.library, p.planner_gen)
    reporting: list[Any] = []
    if (loop.chain_prob > 0 or loop.lead_prob > 0) and len(p.tasks) > 1:
        act = stones = SteppingStones(p.planner, p.library, p.tasks, p.collector.is_feasible,
                                      p.planner_gen, p.rng, loop.chain_prob, loop.lead_prob)
        reporting.append(stones)
    policy = EpsilonExplore(act, explore, loop.explore_epsilon, p.rng, loop.unsure_below,
                            loop.unsure_epsilon, unsure_explore)
    return policy, [*reporting, policy]


def minibatch(p: Parts) -> TensorBatch:
    """B training windows of H steps from D (frames shifted where configured)."""
    o = p.cfg.optim
    decode = o.reconstruction_weight > 0
    b = p.buffer.sample(o.batch_size, o.overshoot, p.rng,
                        window_obs=decode and not decodes_state(p.cfg))
    if o.augment_shift:
        b = _shifted(b, o.augment_shift, p.rng)
    return TensorBatch.from_batch(b, states=decode and decodes_state(p.cfg))


def _shifted(b: Batch, pad: int, rng: np.random.Generator) -> Batch:
    """``b`` with every frame it holds shifted by up to ``pad`` pixels
    (``optim.augment_shift``), each by its own offset drawn from ``rng``."""
    def shift(frames: np.ndarray) -> np.ndarray:
        flat = frames.reshape(-1, *frames.shape[-3:])
        return random_shift(flat, pad, rng).reshape(frames.shape)

    return replace(b, obs=shift(b.obs),
                   window_obs=None if b.window_obs is None else shift(b.window_obs))


def objective(cfg: RunConfig, model: DAFModel, batch: TensorBatch
              ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """The method's loss on ``batch`` and the scalars logged for it: DAF's overshooting
    objective (f_A's BCE and f_pi's likelihood over the rolled-out latents, with the
    terms the config adds), or GC-PlaNet's reward objective."""
    if cfg.method == "gc-planet":
        r = gc_planet_loss(model, batch)
        return r.total, {"loss": r.total, "loss_reward": r.reward,
                         "loss_proposal": r.proposal, "reward_at_goal": r.reward_at_goal,
                         "reward_elsewhere": r.reward_elsewhere}
    o = cfg.optim
    t = overshooting_loss(model, batch, o.reconstruction_weight,
                          goal_skills=model.goal_skills, param_goal_weight=o.param_goal_weight)
    logged = {"loss": t.total, "loss_affordance": t.affordance, "loss_proposal": t.proposal,
              "affordance_accuracy": t.accuracy}
    for name, value in (("loss_reconstruction", t.reconstruction),
                        ("loss_goal_labels", t.goal_labels),
                        ("loss_param_proposal", t.param_proposal),
                        ("loss_probe_labels", t.probe_labels)):
        if value is not None:  # a column only for runs that use it
            logged[name] = value
    return t.total, logged
