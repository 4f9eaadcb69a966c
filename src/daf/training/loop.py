"""Deep Affordance Foresight (Algorithm 1): fit the model, collect with the planner, repeat.

Each iteration runs K updates of the overshooting objective on windows from the replay
buffer D, then R planner rollouts. Exploration: every step of a training rollout, with
probability ``loop.explore_epsilon``, takes an exploratory step instead of the planner's
choice: a random skill with the parameters f_A likes best
(:class:`~daf.planning.explore.AffordanceExplorer`) or a random feasible skill
(:class:`~daf.planning.explore.FeasibleWalk`, ``loop.explorer``); seed episodes are uniformly
random skills or feasible walks (``loop.seed_policy``). The planner itself also mixes
``uniform_mix`` uniform mass into f_pi when sampling skills. With ``loop.unsure_below`` > 0
(beyond the paper) a step whose chosen plan is predicted to complete with probability below
it goes to the explorer (``loop.unsure_explorer``, by default ``loop.explorer``) with
probability ``loop.unsure_epsilon`` (:class:`~daf.planning.policy.EpsilonExplore`).
Every E episodes the greedy planner is evaluated on the validation seeds, per task (with
``loop.eval_num_samples`` plans per decision where that is set).
With ``optim.ema_decay`` > 0 (beyond the paper) a moving average of the weights is the
policy (:attr:`Trainer.acting`): it plans, explores, is evaluated and saved as the model
file, while the updates train the raw weights (:attr:`Trainer.model`).

Method switch (``RunConfig.method``): "daf" fits the overshooting affordance objective and
plans with :class:`~daf.planning.shooting.ShootingPlanner`; "gc-planet" fits the reward
objective of :mod:`daf.baselines.gc_planet` on the same windows and plans with
:class:`~daf.baselines.returns.ReturnPlanner`. Collection, exploration, budgets and
evaluation are shared.
Checkpoints are taken at iteration boundaries, so resuming from one replays exactly what an
uninterrupted run does.

The learner touches the env only through the :class:`Collector` (reset, step,
``is_feasible``) and ``env.library``; it works on any :class:`SkillEnv`.
"""

from __future__ import annotations

import contextlib
import copy
import json
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from daf.agents import make_oracle
from daf.envs.base import SkillEnv
from daf.models.ensemble import DAFEnsemble, build_model
from daf.models.world_model import DAFModel
from daf.planning.explore import AffordanceExplorer, FeasibleWalk, SteppingStones
from daf.planning.methods import make_planner
from daf.planning.policy import (
    EpsilonExplore,
    PlannerPolicy,
    Policy,
    RandomSkillPolicy,
)
from daf.training.archive import CellArchive
from daf.training.augment import random_shift
from daf.training.averaging import update_average
from daf.training.buffer import Batch, Episode, ReplayBuffer
from daf.training.checkpoint import (
    CHECKPOINT_DIR,
    CONFIG_FILE,
    LATEST,
    Checkpoint,
    CheckpointError,
    PolicyFile,
    capture_rng,
    latest_checkpoint,
    load_checkpoint,
    load_policy,
    model_source,
    restore_rng,
    save_checkpoint,
    save_policy,
)
from daf.training.collector import Collector, SerialCollector
from daf.training.config import (
    ConfigError,
    RunConfig,
    check_horizon,
    config_to_dict,
    eval_planner_config,
    validate,
)
from daf.training.curriculum import ScriptedStart
from daf.training.envs import make_env, obs_shape, skeleton_lengths
from daf.training.evaluate import EvalResult, evaluate, evaluate_planner, task_members
from daf.training.logger import ScalarLogger
from daf.training.overshooting import TensorBatch, gc_planet_loss, overshooting_loss

UPDATE_SEED_OFFSET = 7919
"""Added to the run's seed to seed the model updates' generator, so that its stream is not
the planner generator's (seeded with the run's seed itself)."""


@contextlib.contextmanager
def _drawing_from(gen: torch.Generator) -> Iterator[None]:
    """Run the block on torch's global generator set to ``gen``'s state (what
    :class:`torch.nn.Dropout` draws from), advance ``gen`` by what it drew, and leave the
    global generator as it was before the block."""
    with torch.random.fork_rng(devices=[]):
        torch.set_rng_state(gen.get_state())
        yield
        gen.set_state(torch.get_rng_state())


@dataclass(frozen=True)
class TrainSummary:
    """What a call to :meth:`Trainer.run` reached."""

    run_dir: Path
    episodes: int
    updates: int
    last_eval: EvalResult | None


def _counters() -> dict[str, int]:
    return {"episodes": 0, "updates": 0, "iterations": 0, "next_eval": 0, "next_checkpoint": 0}


def part_prefixes(model: DAFModel | DAFEnsemble, parts: tuple[str, ...]) -> tuple[str, ...]:
    """The state-dict prefixes of the named parts (``MODEL_PARTS``) of every member of
    ``model`` ("proposal.", "nets.1.proposal."): a part is a module of the model itself,
    not any submodule of that name (the recurrent f_trans has its own "decoder")."""
    members = model.member_models() if isinstance(model, DAFEnsemble) else [model]
    ids = {id(getattr(m, name)) for m in members for name in parts
           if getattr(m, name, None) is not None}
    return tuple(f"{name}." for name, module in model.named_modules() if id(module) in ids)


class Trainer:
    """Owns the model, optimizer, replay buffer, RNGs and counters of one run."""

    def __init__(
        self,
        cfg: RunConfig,
        run_dir: Path,
        env: SkillEnv | None = None,
        collector: Collector | None = None,
    ) -> None:
        validate(cfg)
        self.cfg = cfg
        self.run_dir = run_dir
        self.env = env if env is not None else make_env(cfg.env)
        check_horizon(cfg, skeleton_lengths(self.env, cfg.env.task))
        self.tasks = task_members(self.env, cfg.env.task)
        self.library = self.env.library
        self.obs_shape = obs_shape(self.env)
        if cfg.optim.augment_shift and len(self.obs_shape) != 3:
            raise ConfigError(f"optim.augment_shift applies to image observations; this env's "
                              f"observations have shape {self.obs_shape}")
        self.state_dim = self.env.state_dim
        with torch.random.fork_rng():
            torch.manual_seed(cfg.seed)
            self.model = build_model(self.library, self.obs_shape, cfg.model, self.state_dim)
        self.model.eval()  # planning mode (no dropout); update() trains, then sets it back
        o = cfg.optim
        self.optimizer: torch.optim.Optimizer = (
            torch.optim.AdamW(self.model.parameters(), lr=o.lr, weight_decay=o.weight_decay)
            if o.weight_decay > 0 else torch.optim.Adam(self.model.parameters(), lr=o.lr))
        self.averaged = self._averaged_model()
        """The moving average of the weights (``optim.ema_decay`` > 0), or None."""
        self.acting = self.model if self.averaged is None else self.averaged
        """The weights that plan, explore, are evaluated and saved as the policy."""
        self.buffer = ReplayBuffer(
            self.obs_shape, self.library.max_params, cfg.loop.buffer_capacity,
            num_tasks=len(self.library.tasks) if cfg.loop.goal_labels == "every-step" else 0,
            state_dim=self.state_dim if self.state_targets else 0,
            num_probes=cfg.loop.affordance_probes)
        self.rng = np.random.default_rng(cfg.seed)
        self.planner_gen = torch.Generator().manual_seed(cfg.seed)
        self.update_gen = torch.Generator().manual_seed(cfg.seed + UPDATE_SEED_OFFSET)
        """What the model updates draw from (``model.dropout``'s masks), checkpointed, so a
        run repeats whatever else in the process drew from torch's global generator."""
        self.start = self._scripted_start()
        self.archive = self._archive()
        self.collector = collector or SerialCollector(
            self.env, goal_labels=cfg.loop.goal_labels,
            probe_follow_ups=cfg.loop.probe_follow_ups, start=self.start,
            archive=self.archive, record_states=self.state_targets,
            affordance_probes=cfg.loop.affordance_probes)
        self.planner = make_planner(cfg.method, self.acting, self.library, cfg.planner)
        self.counters = _counters()
        self.chained = 0
        """Episodes of the last collection that ran as stepping-stone chains."""
        self.led = 0
        """Episodes of the last collection chained behind other goals although plannable."""
        self.unsure_steps = 0
        """Steps of the last collection explored because the plan was unsure."""
        self.counters["next_eval"] = cfg.loop.eval_every or cfg.loop.total_episodes
        self.counters["next_checkpoint"] = cfg.loop.checkpoint_every

    def _averaged_model(self) -> DAFModel | DAFEnsemble | None:
        """A copy of the model that :func:`~daf.training.averaging.update_average` keeps at
        the moving average of its weights (None when ``optim.ema_decay`` is 0)."""
        if self.cfg.optim.ema_decay == 0:
            return None
        averaged = copy.deepcopy(self.model)
        averaged.requires_grad_(False)
        averaged.eval()
        return averaged

    def _scripted_start(self) -> ScriptedStart | None:
        """The privileged scripted starts of ``loop.scripted_start`` (None when off)."""
        loop = self.cfg.loop
        if loop.scripted_start_prob == 0:
            return None
        for name in (loop.scripted_start, *loop.scripted_start_tasks):
            if name not in self.library.tasks:
                raise ConfigError(f"loop.scripted_start: unknown task {name!r}; the env's "
                                  f"tasks are {', '.join(self.library.tasks)}")
        domain = self.cfg.env.domain
        try:
            make_oracle(domain, 0)
        except KeyError as err:
            raise ConfigError(f"loop.scripted_start needs an oracle: {err.args[0]}") from None
        return ScriptedStart(lambda seed: make_oracle(domain, seed), loop.scripted_start,
                             tuple(loop.scripted_start_tasks), loop.scripted_start_prob)

    def _archive(self) -> CellArchive | None:
        """The archive of ``loop.archive_prob`` (None when off)."""
        if self.cfg.loop.archive_prob == 0:
            return None
        if type(self.env).exploration_cell is SkillEnv.exploration_cell:
            raise ConfigError(f"loop.archive_prob > 0 needs exploration cells, which "
                              f"{type(self.env).__name__} does not define")
        if (self.cfg.loop.archive_progress > 0 and type(self.env).exploration_progress
                is SkillEnv.exploration_progress):
            raise ConfigError(f"loop.archive_progress > 0 needs the progress of exploration "
                              f"cells, which {type(self.env).__name__} does not define")
        return CellArchive(self.cfg.loop.archive_prob,
                           progress_weight=self.cfg.loop.archive_progress)

    @property
    def state_targets(self) -> bool:
        """Whether the rows carry the env's state vector, the target of a decoder of the
        state (``model.decoder_target="state"``)."""
        m = self.cfg.model
        return m.obs_decoder and m.decoder_target == "state"

    def init_weights(self, path: Path) -> None:
        """Fine-tuning: start from the weights of another run's model (``cfg.init_from``),
        all but the parts named in ``cfg.init_fresh``, which keep their fresh weights."""
        source = model_source(path)
        policy = load_policy(source)
        if policy.library.describe() != self.library.describe():
            raise ConfigError(f"init_from {source} was trained on a different skill library")
        if policy.obs_shape != self.obs_shape:
            raise ConfigError(f"init_from {source} reads observations of shape "
                              f"{policy.obs_shape}, this env gives {self.obs_shape}")
        if policy.config.model != self.cfg.model:
            raise ConfigError(f"init_from {source} has a different model config; "
                              "fine-tuning needs the same model section")
        fresh = part_prefixes(self.model, self.cfg.init_fresh)
        kept = {k: v for k, v in policy.model.items() if not k.startswith(fresh)}
        self.model.load_state_dict({**self.model.state_dict(), **kept})
        if self.averaged is not None:  # the average starts from the weights fine-tuned
            self.averaged.load_state_dict(self.model.state_dict())

    # ------------------------------------------------------------ checkpoints
    @property
    def checkpoint_path(self) -> Path:
        return self.run_dir / CHECKPOINT_DIR / LATEST

    def save(self) -> Path:
        save_checkpoint(self.checkpoint_path, Checkpoint(
            config=self.cfg,
            library=self.library,
            obs_shape=self.obs_shape,
            model=self.model.state_dict(),
            optimizer=self.optimizer.state_dict(),
            buffer=self.buffer.state_arrays(),
            rng=capture_rng(self.rng, self.planner_gen, self.update_gen),
            counters=self.counters,
            archive=None if self.archive is None else self.archive.state(),
            state_dim=self.state_dim,
            averaged=None if self.averaged is None else self.averaged.state_dict(),
        ))
        self.save_model_snapshot()
        return self.checkpoint_path

    def save_model_snapshot(self) -> Path:
        """A model-only file per checkpoint, ``checkpoints/model_<episodes>.pt`` (for the
        learning-progress figures and for shipping a policy)."""
        path = self.run_dir / CHECKPOINT_DIR / f"model_{self.counters['episodes']:06d}.pt"
        save_policy(path, PolicyFile(self.cfg, self.library, self.obs_shape,
                                     self.acting.state_dict(), self.counters["episodes"],
                                     self.state_dim))
        return path

    def restore(self, ckpt: Checkpoint, path: Path) -> None:
        if ckpt.library.describe() != self.library.describe() or ckpt.obs_shape != self.obs_shape:
            raise CheckpointError(f"checkpoint {path} was written for a different env")
        if self.averaged is not None and ckpt.averaged is None:
            raise CheckpointError(f"checkpoint {path} holds no averaged weights, which this "
                                  "run's optim.ema_decay needs")
        try:
            self.model.load_state_dict(ckpt.model)
            self.optimizer.load_state_dict(ckpt.optimizer)
            self.buffer.load_arrays(ckpt.buffer)
            if self.averaged is not None and ckpt.averaged is not None:  # checked above
                self.averaged.load_state_dict(ckpt.averaged)
        except (RuntimeError, ValueError, KeyError) as err:
            first = str(err).strip().splitlines()[0]
            raise CheckpointError(f"corrupt checkpoint {path}: {first}") from None
        restore_rng(ckpt.rng, self.rng, self.planner_gen, self.update_gen)
        self.counters = dict(ckpt.counters)
        if self.archive is not None:
            if ckpt.archive is None:
                raise CheckpointError(f"checkpoint {path} holds no archive, which this run's "
                                      "loop.archive_prob needs")
            self.archive.load(ckpt.archive)

    # ------------------------------------------------------------------ steps
    def _train_seeds(self, n: int) -> list[int]:
        """Fresh env seeds below ``eval_seed``, so training never sees evaluation episodes
        (nor the test seeds above them: ``daf.training.seeds``)."""
        return [int(s) for s in self.rng.integers(self.cfg.loop.eval_seed, size=n)]

    def _walk(self) -> FeasibleWalk:
        return FeasibleWalk(self.library, self.rng, self.collector.is_feasible,
                            tries=self.cfg.loop.walk_tries)

    def _explorer(self, name: str) -> Policy:
        """The exploratory policy ``name`` ("feasible-walk" or "affordance")."""
        if name == "feasible-walk":
            return self._walk()
        return AffordanceExplorer(self.acting, self.library, self.planner_gen,
                                  selection=self.cfg.loop.explore_params)

    def _collect(self, n: int, random_only: bool) -> list[Episode]:
        loop = self.cfg.loop
        policy: Policy
        self.chained = self.led = self.unsure_steps = 0
        stones: SteppingStones | None = None
        unsure: EpsilonExplore | None = None
        if random_only:
            policy = (self._walk() if loop.seed_policy == "feasible-walk"
                      else RandomSkillPolicy(self.library, self.rng))
        else:
            explore = self._explorer(loop.explorer)
            unsure_explore = (explore if loop.unsure_explorer in ("", loop.explorer)
                              else self._explorer(loop.unsure_explorer))
            act: Policy = PlannerPolicy(self.planner, self.library, self.planner_gen,
                                        follow_up=loop.probe_follow_ups)
            if (loop.chain_prob > 0 or loop.lead_prob > 0) and len(self.tasks) > 1:
                act = stones = SteppingStones(
                    self.planner, self.library, self.tasks, self.collector.is_feasible,
                    self.planner_gen, self.rng, loop.chain_prob, loop.chain_below,
                    loop.lead_prob, follow_up=loop.probe_follow_ups)
            policy = unsure = EpsilonExplore(act, explore, loop.explore_epsilon, self.rng,
                                             loop.unsure_below, loop.unsure_epsilon,
                                             unsure_explore)
        episodes = self.collector.collect(policy, self._train_seeds(n), task=self.cfg.env.task)
        if stones is not None:
            self.chained, self.led = stones.chained_episodes, stones.led_episodes
        if unsure is not None:
            self.unsure_steps = unsure.unsure_steps
        self.buffer.add(episodes)
        self.counters["episodes"] += len(episodes)
        return episodes

    def update(self) -> dict[str, float]:
        """K (``optim.updates_per_iter``) model updates on minibatches from the replay buffer,
        drawn with the trainer's generator; returns the mean of each logged loss term. An
        ensemble's members each get their own minibatch per update and their losses are
        summed (the logged scalars are the members' means). Public so that a script can
        refit a restored run without collecting (``scripts/refit_checkpoint.py``)."""
        o = self.cfg.optim
        sums: dict[str, float] = {}
        members = (self.model.member_models() if isinstance(self.model, DAFEnsemble)
                   else [self.model])
        for member in members:  # model.obs_norm: mu, sigma from the data before update 1
            if not member.obs_norm_fitted:
                member.fit_obs_norm(torch.from_numpy(self.buffer.obs))
        self.model.train()
        with _drawing_from(self.update_gen):
            for i in range(o.updates_per_iter):
                self._update_step(members, sums, self.counters["updates"] + i + 1)
        self.counters["updates"] += o.updates_per_iter
        self.model.eval()
        return {key: value / o.updates_per_iter for key, value in sums.items()}

    def _update_step(self, members: list[DAFModel], sums: dict[str, float], count: int) -> None:
        """One gradient step on every member's own minibatch (the ``count``-th update of the
        run); adds the members' mean of each loss term to ``sums``."""
        o = self.cfg.optim
        total = torch.zeros(())
        for member in members:
            member_total, parts = self._loss(member, self._sample_batch())
            total = total + member_total
            for key, value in parts.items():
                sums[key] = sums.get(key, 0.0) + float(value.detach()) / len(members)
        self.optimizer.zero_grad(set_to_none=True)
        total.backward()  # type: ignore[no-untyped-call]
        for member in members:  # clipped per member: as if each were trained alone
            torch.nn.utils.clip_grad_norm_(member.parameters(), o.grad_clip)
        self.optimizer.step()
        if self.averaged is not None:
            update_average(self.averaged, self.model, o.ema_decay, count)

    def _sample_batch(self) -> TensorBatch:
        o = self.cfg.optim
        decode = o.reconstruction_weight > 0
        b = self.buffer.sample(o.batch_size, o.overshoot, self.rng,
                               window_obs=o.consistency_weight > 0
                               or (decode and not self.state_targets),
                               later_frame=o.distill_weight > 0)
        if o.augment_shift:
            b = self._augmented(b, o.augment_shift)
        return TensorBatch.from_batch(b, states=decode and self.state_targets)

    def _augmented(self, b: Batch, pad: int) -> Batch:
        """``b`` with every frame it holds shifted (``optim.augment_shift``), each by its
        own offset drawn from the trainer's generator."""
        def shift(frames: np.ndarray) -> np.ndarray:
            flat = frames.reshape(-1, *frames.shape[-3:])
            return random_shift(flat, pad, self.rng).reshape(frames.shape)

        return replace(b, obs=shift(b.obs),
                       later_obs=None if b.later_obs is None else shift(b.later_obs),
                       window_obs=None if b.window_obs is None else shift(b.window_obs))

    def _loss(
        self, model: DAFModel, batch: TensorBatch
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The method's objective for ``model`` (the run's model or one ensemble member)
        and the scalars logged for it."""
        w = self.cfg.optim.proposal_weight
        if self.cfg.method == "gc-planet":
            r = gc_planet_loss(model, batch, w)
            return r.total, {"loss": r.total, "loss_reward": r.reward,
                             "loss_proposal": r.proposal, "reward_at_goal": r.reward_at_goal,
                             "reward_elsewhere": r.reward_elsewhere}
        o = self.cfg.optim
        t = overshooting_loss(model, batch, w, o.consistency_weight,
                              o.reconstruction_weight, goal_skills=model.goal_skills,
                              param_goal_weight=o.param_goal_weight,
                              distill_weight=o.distill_weight)
        logged = {"loss": t.total, "loss_affordance": t.affordance,
                  "loss_proposal": t.proposal, "affordance_accuracy": t.accuracy}
        if t.consistency is not None:  # a column only for runs that use it
            logged["loss_consistency"] = t.consistency
        if t.reconstruction is not None:
            logged["loss_reconstruction"] = t.reconstruction
        if t.goal_labels is not None:
            logged["loss_goal_labels"] = t.goal_labels
        if t.param_proposal is not None:
            logged["loss_param_proposal"] = t.param_proposal
        if t.probe_labels is not None:
            logged["loss_probe_labels"] = t.probe_labels
        if t.distill is not None and t.later is not None:
            logged["loss_distill"] = t.distill
            logged["loss_later_affordance"] = t.later.affordance
            if t.later.reconstruction is not None:  # the encoder's own reading of the state
                logged["loss_later_reconstruction"] = t.later.reconstruction
        return t.total, logged

    def evaluate(self) -> EvalResult:
        loop, planner_cfg = self.cfg.loop, eval_planner_config(self.cfg)
        if self.cfg.method != "daf":
            planner = (self.planner if planner_cfg == self.cfg.planner else
                       make_planner(self.cfg.method, self.acting, self.library, planner_cfg))
            return evaluate_planner(planner, self.env, self.tasks, loop.eval_episodes,
                                    loop.eval_seed)
        return evaluate(self.acting, self.env, planner_cfg, self.tasks,
                        loop.eval_episodes, loop.eval_seed)

    # ------------------------------------------------------------------- loop
    def run(self, stop_after: int | None = None, threads: int | None = None) -> TrainSummary:
        """Train until ``loop.total_episodes`` (or until ``stop_after`` episodes, then
        checkpoint and return as if interrupted; a run already there returns at once).
        ``threads`` overrides ``loop.torch_threads`` for this call alone (a machine setting:
        the run's config, and so its checkpoint, keep their own)."""
        loop, c = self.cfg.loop, self.counters
        torch.set_num_threads(loop.torch_threads if threads is None else threads)
        fresh = c["episodes"] == 0
        logger = ScalarLogger(self.run_dir, resume_step=None if fresh else c["episodes"])
        bar = tqdm(total=loop.total_episodes, initial=c["episodes"], unit="ep", disable=None,
                   desc="daf train")
        last_eval: EvalResult | None = None
        try:
            if fresh:
                seeded = self._collect(loop.seed_episodes, random_only=True)
                bar.update(len(seeded))
                logger.log("seed", c["episodes"], {
                    "train_success": float(np.mean([e.success for e in seeded])),
                    "buffer_steps": len(self.buffer)})
            while c["episodes"] < loop.total_episodes and (
                    stop_after is None or c["episodes"] < stop_after):
                start = time.perf_counter()
                stats = self.update()
                n = min(loop.rollouts_per_iter, loop.total_episodes - c["episodes"])
                episodes = self._collect(n, random_only=False)
                c["iterations"] += 1
                bar.update(len(episodes))
                stats["train_success"] = float(np.mean([e.success for e in episodes]))
                for task in self.tasks:  # every task every row: the CSV header is fixed
                    mine = [e.success for e in episodes
                            if e.task == self.library.task_index(task)]
                    stats[f"train_success/{task}"] = float(np.mean(mine)) if mine else np.nan
                if self.cfg.loop.chain_prob > 0:
                    stats["chained_episodes"] = self.chained
                if self.cfg.loop.lead_prob > 0:
                    stats["led_episodes"] = self.led
                if self.cfg.loop.unsure_below > 0:
                    stats["unsure_steps"] = self.unsure_steps
                if self.archive is not None:
                    stats["archive_starts"] = self.archive.started
                    stats["archive_cells"] = len(self.archive.cells)
                    stats["archive_replays_cut"] = self.archive.replays_cut
                if self.start is not None:
                    stats["scripted_starts"] = self.start.started
                    stats["scripted_reached"] = self.start.reached
                if self.cfg.loop.probe_follow_ups:
                    stats["follow_ups"] = self.collector.follow_ups
                    stats["follow_ups_refuted"] = self.collector.refuted
                if self.cfg.loop.affordance_probes:
                    stats["probes"] = self.collector.probes
                    stats["probes_afforded"] = self.collector.probes_afforded
                stats["buffer_steps"] = len(self.buffer)
                stats["wall_s"] = time.perf_counter() - start
                logger.log("train", c["episodes"], stats)
                done = c["episodes"] >= loop.total_episodes
                if loop.eval_episodes > 0 and (c["episodes"] >= c["next_eval"] or done):
                    last_eval = self._log_eval(logger)
                    bar.set_postfix(success=f"{last_eval.mean:.2f}")
                    while c["next_eval"] <= c["episodes"]:
                        c["next_eval"] += loop.eval_every or loop.total_episodes
                stop = stop_after is not None and c["episodes"] >= stop_after
                if c["episodes"] >= c["next_checkpoint"] or done or stop:
                    while c["next_checkpoint"] <= c["episodes"]:
                        c["next_checkpoint"] += loop.checkpoint_every
                    self.save()
                if stop:
                    break
        finally:
            bar.close()
            logger.close()
        return TrainSummary(self.run_dir, c["episodes"], c["updates"], last_eval)

    def _log_eval(self, logger: ScalarLogger) -> EvalResult:
        result = self.evaluate()
        values = {f"success/{t}": s for t, s in result.success.items()}
        values["success/mean"] = result.mean
        logger.log("eval", self.counters["episodes"], values)
        return result


def train(cfg: RunConfig, run_dir: Path, stop_after: int | None = None,
          threads: int | None = None) -> TrainSummary:
    """Start a new run in ``run_dir`` (created; must not hold a run already); ``threads``
    as in :meth:`Trainer.run`."""
    validate(cfg)
    if (run_dir / CONFIG_FILE).exists():
        raise ConfigError(f"run folder {run_dir} already holds a run; resume it or pick a new one")
    trainer = Trainer(cfg, run_dir)
    if cfg.init_from is not None:  # a resumed run has these weights in its checkpoint
        trainer.init_weights(Path(cfg.init_from))
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / CONFIG_FILE).write_text(json.dumps(config_to_dict(cfg), indent=2) + "\n")
    return trainer.run(stop_after=stop_after, threads=threads)


def resume(run_dir: Path, stop_after: int | None = None,
           threads: int | None = None) -> TrainSummary:
    """Continue the run in ``run_dir`` from its latest checkpoint; ``threads`` as in
    :meth:`Trainer.run` (a run resumed on another thread count need not be
    bit-identical to one that never stopped: sums may be reduced in another order)."""
    path = latest_checkpoint(run_dir)
    ckpt = load_checkpoint(path)
    trainer = Trainer(ckpt.config, run_dir)
    trainer.restore(ckpt, path)
    return trainer.run(stop_after=stop_after, threads=threads)
