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

import json
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from daf.envs.base import SkillEnv
from daf.models.world_model import DAFModel, build_model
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
from daf.training.envs import (
    check_same_env,
    env_config_of,
    make_env,
    obs_shape,
    skeleton_lengths,
)
from daf.training.evaluate import EvalResult, evaluate, evaluate_planner, task_members
from daf.training.logger import ScalarLogger
from daf.training.overshooting import TensorBatch, gc_planet_loss, overshooting_loss


@dataclass(frozen=True)
class TrainSummary:
    """What a call to :meth:`Trainer.run` reached."""

    run_dir: Path
    episodes: int
    updates: int
    last_eval: EvalResult | None


def _counters() -> dict[str, int]:
    return {"episodes": 0, "updates": 0, "iterations": 0, "next_eval": 0, "next_checkpoint": 0}


def part_prefixes(model: DAFModel, parts: tuple[str, ...]) -> tuple[str, ...]:
    """The state-dict prefixes of the named parts (``MODEL_PARTS``) of ``model``
    ("proposal."): a part is a module of the model itself, not any submodule of that name
    (the recurrent f_trans has its own "decoder")."""
    return tuple(f"{name}." for name in parts if getattr(model, name, None) is not None)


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
        if env is not None:  # the env object wins; the config records what builds it again
            cfg = replace(cfg, env=env_config_of(env, cfg.env))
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
        self.model.eval()  # planning mode; update() trains, then sets it back
        self.optimizer: torch.optim.Optimizer = torch.optim.Adam(self.model.parameters(),
                                                                 lr=cfg.optim.lr)
        self.buffer = ReplayBuffer(
            self.obs_shape, self.library.max_params, cfg.loop.buffer_capacity,
            num_tasks=len(self.library.tasks) if cfg.loop.goal_labels == "every-step" else 0,
            state_dim=self.state_dim if self.state_targets else 0,
            num_probes=cfg.loop.affordance_probes)
        self.rng = np.random.default_rng(cfg.seed)
        self.planner_gen = torch.Generator().manual_seed(cfg.seed)
        self.archive = self._archive()
        self.collector = collector or SerialCollector(
            self.env, goal_labels=cfg.loop.goal_labels,
            archive=self.archive, record_states=self.state_targets,
            affordance_probes=cfg.loop.affordance_probes)
        self.planner = make_planner(cfg.method, self.model, self.library, cfg.planner)
        self.counters = _counters()
        self.chained = 0
        """Episodes of the last collection that ran as stepping-stone chains."""
        self.led = 0
        """Episodes of the last collection chained behind other goals although plannable."""
        self.unsure_steps = 0
        """Steps of the last collection explored because the plan was unsure."""
        self.counters["next_eval"] = cfg.loop.eval_every or cfg.loop.total_episodes
        self.counters["next_checkpoint"] = cfg.loop.checkpoint_every

    def _archive(self) -> CellArchive | None:
        """The archive of ``loop.archive_prob`` (None when off)."""
        if self.cfg.loop.archive_prob == 0:
            return None
        if type(self.env).exploration_cell is SkillEnv.exploration_cell:
            raise ConfigError(f"loop.archive_prob > 0 needs exploration cells, which "
                              f"{type(self.env).__name__} does not define")
        return CellArchive(self.cfg.loop.archive_prob)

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
            rng=capture_rng(self.rng, self.planner_gen),
            counters=self.counters,
            archive=None if self.archive is None else self.archive.state(),
            state_dim=self.state_dim,
        ))
        self.save_model_snapshot()
        return self.checkpoint_path

    def save_model_snapshot(self) -> Path:
        """A model-only file per checkpoint, ``checkpoints/model_<episodes>.pt`` (for the
        learning-progress figures and for shipping a policy)."""
        path = self.run_dir / CHECKPOINT_DIR / f"model_{self.counters['episodes']:06d}.pt"
        save_policy(path, PolicyFile(self.cfg, self.library, self.obs_shape,
                                     self.model.state_dict(), self.counters["episodes"],
                                     self.state_dim))
        return path

    def restore(self, ckpt: Checkpoint, path: Path) -> None:
        try:
            check_same_env(f"checkpoint {path}", ckpt.library, ckpt.obs_shape, self.env,
                           self.cfg.env.domain)
        except ConfigError as err:
            raise CheckpointError(str(err)) from None
        try:
            self.model.load_state_dict(ckpt.model)
            self.optimizer.load_state_dict(ckpt.optimizer)
            self.buffer.load_arrays(ckpt.buffer)
        except (RuntimeError, ValueError, KeyError) as err:
            first = str(err).strip().splitlines()[0]
            raise CheckpointError(f"corrupt checkpoint {path}: {first}") from None
        restore_rng(ckpt.rng, self.rng, self.planner_gen)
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
        return AffordanceExplorer(self.model, self.library, self.planner_gen,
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
            act: Policy = PlannerPolicy(self.planner, self.library, self.planner_gen)
            if (loop.chain_prob > 0 or loop.lead_prob > 0) and len(self.tasks) > 1:
                act = stones = SteppingStones(
                    self.planner, self.library, self.tasks, self.collector.is_feasible,
                    self.planner_gen, self.rng, loop.chain_prob, loop.lead_prob)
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
        drawn with the trainer's generator; returns the mean of each logged loss term.
        Public so that a script can refit a restored run without collecting."""
        o = self.cfg.optim
        sums: dict[str, float] = {}
        self.model.train()
        for _ in range(o.updates_per_iter):
            self._update_step(sums)
        self.counters["updates"] += o.updates_per_iter
        self.model.eval()
        return {key: value / o.updates_per_iter for key, value in sums.items()}

    def _update_step(self, sums: dict[str, float]) -> None:
        """One gradient step on a minibatch; adds each loss term to ``sums``."""
        o = self.cfg.optim
        total, parts = self._loss(self.model, self._sample_batch())
        for key, value in parts.items():
            sums[key] = sums.get(key, 0.0) + float(value.detach())
        self.optimizer.zero_grad(set_to_none=True)
        total.backward()  # type: ignore[no-untyped-call]
        torch.nn.utils.clip_grad_norm_(self.model.parameters(), o.grad_clip)
        self.optimizer.step()

    def _sample_batch(self) -> TensorBatch:
        o = self.cfg.optim
        decode = o.reconstruction_weight > 0
        b = self.buffer.sample(o.batch_size, o.overshoot, self.rng,
                               window_obs=decode and not self.state_targets)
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
                       window_obs=None if b.window_obs is None else shift(b.window_obs))

    def _loss(
        self, model: DAFModel, batch: TensorBatch
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The method's objective for ``model`` and the scalars logged for it."""
        if self.cfg.method == "gc-planet":
            r = gc_planet_loss(model, batch)
            return r.total, {"loss": r.total, "loss_reward": r.reward,
                             "loss_proposal": r.proposal, "reward_at_goal": r.reward_at_goal,
                             "reward_elsewhere": r.reward_elsewhere}
        o = self.cfg.optim
        t = overshooting_loss(model, batch, o.reconstruction_weight,
                              goal_skills=model.goal_skills,
                              param_goal_weight=o.param_goal_weight)
        logged = {"loss": t.total, "loss_affordance": t.affordance,
                  "loss_proposal": t.proposal, "affordance_accuracy": t.accuracy}
        if t.reconstruction is not None:  # a column only for runs that use it
            logged["loss_reconstruction"] = t.reconstruction
        if t.goal_labels is not None:
            logged["loss_goal_labels"] = t.goal_labels
        if t.param_proposal is not None:
            logged["loss_param_proposal"] = t.param_proposal
        if t.probe_labels is not None:
            logged["loss_probe_labels"] = t.probe_labels
        return t.total, logged

    def evaluate(self) -> EvalResult:
        loop, planner_cfg = self.cfg.loop, eval_planner_config(self.cfg)
        if self.cfg.method != "daf":
            planner = (self.planner if planner_cfg == self.cfg.planner else
                       make_planner(self.cfg.method, self.model, self.library, planner_cfg))
            return evaluate_planner(planner, self.env, self.tasks, loop.eval_episodes,
                                    loop.eval_seed)
        return evaluate(self.model, self.env, planner_cfg, self.tasks,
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
        if fresh and not (self.run_dir / CONFIG_FILE).exists():  # a run started from Python
            self.run_dir.mkdir(parents=True, exist_ok=True)
            (self.run_dir / CONFIG_FILE).write_text(
                json.dumps(config_to_dict(self.cfg), indent=2) + "\n")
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
          threads: int | None = None, env: SkillEnv | None = None) -> TrainSummary:
    """Start a new run in ``run_dir`` (created; must not hold a run already); ``threads``
    as in :meth:`Trainer.run`; ``env``: an env object to train in instead of building
    ``cfg.env`` (the run's config then records the env's spec, :func:`env_config_of`)."""
    validate(cfg)
    if (run_dir / CONFIG_FILE).exists():
        raise ConfigError(f"run folder {run_dir} already holds a run; resume it or pick a new one")
    trainer = Trainer(cfg, run_dir, env=env)
    if cfg.init_from is not None:  # a resumed run has these weights in its checkpoint
        trainer.init_weights(Path(cfg.init_from))
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / CONFIG_FILE).write_text(json.dumps(config_to_dict(trainer.cfg), indent=2) + "\n")
    return trainer.run(stop_after=stop_after, threads=threads)


def resume(run_dir: Path, stop_after: int | None = None,
           threads: int | None = None, env: SkillEnv | None = None) -> TrainSummary:
    """Continue the run in ``run_dir`` from its latest checkpoint; ``threads`` as in
    :meth:`Trainer.run` (a run resumed on another thread count need not be
    bit-identical to one that never stopped: sums may be reduced in another order)."""
    path = latest_checkpoint(run_dir)
    ckpt = load_checkpoint(path)
    trainer = Trainer(ckpt.config, run_dir, env=env)
    trainer.restore(ckpt, path)
    return trainer.run(stop_after=stop_after, threads=threads)
