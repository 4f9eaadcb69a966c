"""Deep Affordance Foresight (Algorithm 1): fit the model, collect with the planner, repeat.

:meth:`Trainer.run` is the paper's loop: seed D with random-skill episodes, then per
iteration K updates of the overshooting objective on windows of D and R planner rollouts
added to D, evaluating every E episodes; the parts it works with are built in one place,
:func:`daf.training.parts.build`, and report their own stats.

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
uninterrupted run does. A run folder is locked by the process training in it
(:func:`~daf.training.runfolder.run_lock`); a loss or weight that becomes non-finite stops
the run (:class:`TrainingDiverged`) with the last checkpoint as it was.

The learner touches the env only through the :class:`Collector` (reset, step,
``is_feasible``) and ``env.library``; it works on any :class:`SkillEnv`.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from daf.envs.base import SkillEnv
from daf.errors import DafError
from daf.models.world_model import DAFModel
from daf.planning.methods import make_planner
from daf.training.buffer import Episode
from daf.training.checkpoint import (
    CHECKPOINT_DIR,
    CONFIG_FILE,
    LATEST,
    Checkpoint,
    CheckpointError,
    PolicyFile,
    capture_rng,
    load_policy,
    load_weights,
    model_source,
    restore_rng,
    save_checkpoint,
    save_policy,
)
from daf.training.collector import Collector
from daf.training.config import ConfigError, RunConfig, config_to_dict, eval_planner_config
from daf.training.envs import check_same_env, env_config_of, make_env
from daf.training.evaluate import EvalResult, evaluate, evaluate_planner
from daf.training.logger import ScalarLogger
from daf.training.overshooting import TensorBatch
from daf.training.parts import Parts, build, minibatch, objective, training_policy
from daf.training.runfolder import atomic_write_text
from daf.training.validation import validate


class TrainingDiverged(DafError):
    """A loss or a weight became non-finite; the run stopped before its next checkpoint."""


@dataclass(frozen=True)
class TrainSummary:
    """What a call to :meth:`Trainer.run` reached."""

    run_dir: Path
    episodes: int
    updates: int
    last_eval: EvalResult | None


def _counters() -> dict[str, int]:
    return {"episodes": 0, "updates": 0, "iterations": 0, "next_eval": 0, "next_checkpoint": 0}


def part_prefixes(model: torch.nn.Module, parts: tuple[str, ...]) -> tuple[str, ...]:
    """The state-dict prefixes of the named parts (``MODEL_PARTS``) of ``model``
    ("proposal."): a part is a module of the model itself, not any submodule of that name
    (the recurrent f_trans has its own "decoder")."""
    return tuple(f"{name}." for name in parts if getattr(model, name, None) is not None)


def write_run_config(cfg: RunConfig, run_dir: Path) -> None:
    """``run_dir/config.json``, written atomically."""
    atomic_write_text(run_dir / CONFIG_FILE, json.dumps(config_to_dict(cfg), indent=2) + "\n")


class Trainer:
    """One run: its parts (:class:`~daf.training.parts.Parts`), counters and folder."""

    def __init__(self, cfg: RunConfig, run_dir: Path, env: SkillEnv | None = None,
                 collector: Collector | None = None) -> None:
        validate(cfg)
        if env is not None:  # the env object wins; the config records what builds it again
            cfg = replace(cfg, env=env_config_of(env, cfg.env))
        self.cfg = cfg
        self.run_dir = run_dir
        self.parts: Parts = build(cfg, env if env is not None else make_env(cfg.env),
                                  collector)
        self.counters = _counters()
        self.counters["next_eval"] = cfg.loop.eval_every or cfg.loop.total_episodes
        self.counters["next_checkpoint"] = cfg.loop.checkpoint_every
        self.saved_at: int | None = None
        """Episodes of the run's last checkpoint written or restored (None: none yet)."""

    # The parts by name, for callers that reach into a trainer.
    env = property(lambda self: self.parts.env)
    library = property(lambda self: self.parts.library)
    tasks = property(lambda self: self.parts.tasks)
    obs_shape = property(lambda self: self.parts.obs_shape)
    state_dim = property(lambda self: self.parts.state_dim)
    model = property(lambda self: self.parts.model)
    optimizer = property(lambda self: self.parts.optimizer)
    buffer = property(lambda self: self.parts.buffer)
    rng = property(lambda self: self.parts.rng)
    planner_gen = property(lambda self: self.parts.planner_gen)
    archive = property(lambda self: self.parts.archive)
    collector = property(lambda self: self.parts.collector)
    planner = property(lambda self: self.parts.planner)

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

    # ------------------------------------------------------------------- Algorithm 1
    def run(self, stop_after: int | None = None, threads: int | None = None) -> TrainSummary:
        """Train until ``loop.total_episodes`` (or until ``stop_after`` episodes, then
        checkpoint and return as if interrupted; a run already there returns at once).
        ``threads`` overrides ``loop.torch_threads`` for this call alone (a machine setting:
        the run's config, and so its checkpoint, keep their own)."""
        loop, c = self.cfg.loop, self.counters
        torch.set_num_threads(loop.torch_threads if threads is None else threads)
        fresh = c["episodes"] == 0
        if fresh and not (self.run_dir / CONFIG_FILE).exists():  # a run started from Python
            write_run_config(self.cfg, self.run_dir)
        logger = ScalarLogger(self.run_dir, resume_step=None if fresh else c["episodes"])
        bar = tqdm(total=loop.total_episodes, initial=c["episodes"], unit="ep", disable=None,
                   desc="daf train")
        last_eval: EvalResult | None = None
        try:
            if fresh:  # seed D with random-skill episodes
                bar.set_description("daf train: seed")
                seeded, _ = self._collect(loop.seed_episodes, seeding=True,
                                          progress=bar.update)
                logger.log("seed", c["episodes"], {
                    "train_success": float(np.mean([e.success for e in seeded])),
                    "buffer_steps": len(self.buffer)})
            while c["episodes"] < loop.total_episodes and (
                    stop_after is None or c["episodes"] < stop_after):
                start = time.perf_counter()
                bar.set_description("daf train: update")
                stats = self.update()  # K updates of the model on windows of D
                bar.set_description("daf train: collect")
                n = min(loop.rollouts_per_iter, loop.total_episodes - c["episodes"])
                episodes, reported = self._collect(n, seeding=False, progress=bar.update)
                c["iterations"] += 1
                stats.update(self._success(episodes))
                stats.update(reported)
                stats["buffer_steps"] = len(self.buffer)
                stats["wall_s"] = time.perf_counter() - start
                logger.log("train", c["episodes"], stats)
                done = c["episodes"] >= loop.total_episodes
                if loop.eval_episodes > 0 and (c["episodes"] >= c["next_eval"] or done):
                    bar.set_description("daf train: evaluate")
                    last_eval = self._log_eval(logger)  # greedy MPC on the validation seeds
                    bar.set_postfix(success=f"{last_eval.mean:.2f}")
                    while c["next_eval"] <= c["episodes"]:
                        c["next_eval"] += loop.eval_every or loop.total_episodes
                stop = stop_after is not None and c["episodes"] >= stop_after
                if c["episodes"] >= c["next_checkpoint"] or done or stop:
                    while c["next_checkpoint"] <= c["episodes"]:
                        c["next_checkpoint"] += loop.checkpoint_every
                    logger.flush()
                    self.save()
                if stop:
                    break
        finally:
            bar.close()
            logger.close()
        return TrainSummary(self.run_dir, c["episodes"], c["updates"], last_eval)

    def _collect(self, n: int, seeding: bool,
                 progress: Callable[[int], object] | None = None
                 ) -> tuple[list[Episode], dict[str, float]]:
        """Run ``n`` training episodes with the seed policy or the planner and its
        exploration, add them to D, and return them with what the collection's parts
        report (stepping stones, unsure steps, archive starts, affordance probes)."""
        policy, reporting = training_policy(self.parts, seeding)
        episodes = self.collector.collect(
            policy, self._train_seeds(n), task=self.cfg.env.task,
            progress=None if progress is None else (lambda episode: progress(1)))
        self.buffer.add(episodes)
        self.counters["episodes"] += len(episodes)
        stats: dict[str, float] = {}
        for part in (*reporting, self.archive, self.collector):
            if part is not None:
                stats.update(part.stats())
        return episodes, stats

    def _train_seeds(self, n: int) -> list[int]:
        """Fresh env seeds below ``eval_seed``, so training never sees evaluation episodes
        (nor the test seeds above them: ``daf.training.seeds``)."""
        return [int(s) for s in self.rng.integers(self.cfg.loop.eval_seed, size=n)]

    def _success(self, episodes: list[Episode]) -> dict[str, float]:
        """The collection's success, over all and per task (every task every row: the CSV
        header is fixed)."""
        out = {"train_success": float(np.mean([e.success for e in episodes]))}
        for task in self.tasks:
            mine = [e.success for e in episodes if e.task == self.library.task_index(task)]
            out[f"train_success/{task}"] = float(np.mean(mine)) if mine else np.nan
        return out

    def update(self) -> dict[str, float]:
        """K (``optim.updates_per_iter``) model updates on minibatches from the replay buffer,
        drawn with the run's generator; returns the mean of each logged loss term.
        Public so that a script can refit a restored run without collecting."""
        o = self.cfg.optim
        if len(self.buffer) == 0:
            raise ConfigError(f"the replay buffer holds no episode to train on: "
                              f"loop.buffer_capacity ({self.cfg.loop.buffer_capacity} rows) is "
                              "smaller than one episode; raise it (an episode takes up to a "
                              "few times the step budget in rows)")
        sums: dict[str, float] = {}
        self.model.train()
        for _ in range(o.updates_per_iter):
            self._update_step(sums)
        self.counters["updates"] += o.updates_per_iter
        self.model.eval()
        for name, weight in self.model.named_parameters():
            if not bool(torch.isfinite(weight).all()):
                self._diverged(f"weight {name} became non-finite", self.counters["updates"])
        return {key: value / o.updates_per_iter for key, value in sums.items()}

    def _update_step(self, sums: dict[str, float]) -> None:
        """One gradient step on a minibatch; adds each loss term to ``sums``."""
        total, logged = self._loss(self.model, minibatch(self.parts))
        for key, value in logged.items():
            sums[key] = sums.get(key, 0.0) + float(value.detach())
        loss = float(total.detach())
        if not math.isfinite(loss):
            self._diverged(f"the loss became {loss}", self.counters["updates"] + 1)
        self.optimizer.zero_grad(set_to_none=True)
        total.backward()  # type: ignore[no-untyped-call]
        torch.nn.utils.clip_grad_norm_(self.model.parameters(), self.cfg.optim.grad_clip)
        self.optimizer.step()

    def _loss(self, model: DAFModel, batch: TensorBatch
              ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        return objective(self.cfg, model, batch)

    def _diverged(self, what: str, update: int) -> None:
        """Raise :class:`TrainingDiverged`: ``what`` happened at the ``update``-th update."""
        kept = (f"the last checkpoint, {self.checkpoint_path} at episode {self.saved_at}, "
                "is kept" if self.saved_at is not None else "no checkpoint was written")
        raise TrainingDiverged(
            f"training stopped: {what} at update {update} (episode "
            f"{self.counters['episodes']}); {kept}; lower optim.lr or optim.grad_clip")

    def evaluate(self) -> EvalResult:
        """Greedy MPC on ``loop.eval_episodes`` validation episodes per task."""
        loop, planner_cfg = self.cfg.loop, eval_planner_config(self.cfg)
        if self.cfg.method != "daf":
            planner = (self.planner if planner_cfg == self.cfg.planner else
                       make_planner(self.cfg.method, self.model, self.library, planner_cfg))
            return evaluate_planner(planner, self.env, self.tasks, loop.eval_episodes,
                                    loop.eval_seed)
        return evaluate(self.model, self.env, planner_cfg, self.tasks,
                        loop.eval_episodes, loop.eval_seed)

    def _log_eval(self, logger: ScalarLogger) -> EvalResult:
        result = self.evaluate()
        values = {f"success/{t}": s for t, s in result.success.items()}
        values["success/mean"] = result.mean
        logger.log("eval", self.counters["episodes"], values)
        return result

    # ------------------------------------------------------------------- checkpoints
    @property
    def checkpoint_path(self) -> Path:
        return self.run_dir / CHECKPOINT_DIR / LATEST

    @property
    def snapshot_path(self) -> Path:
        """``checkpoints/model_<episodes>.pt`` of the current episode count."""
        return self.run_dir / CHECKPOINT_DIR / f"model_{self.counters['episodes']:06d}.pt"

    def save(self) -> Path:
        """Write the model snapshot of this episode count, then the checkpoint: a kill
        between the two leaves the previous checkpoint, which replays to both."""
        self.save_model_snapshot()
        save_checkpoint(self.checkpoint_path, Checkpoint(
            config=self.cfg, library=self.library, obs_shape=self.obs_shape,
            model=self.model.state_dict(), optimizer=self.optimizer.state_dict(),
            buffer=self.buffer.state_arrays(), rng=capture_rng(self.rng, self.planner_gen),
            counters=self.counters,
            archive=None if self.archive is None else self.archive.state(),
            state_dim=self.state_dim))
        self.saved_at = self.counters["episodes"]
        return self.checkpoint_path

    def save_model_snapshot(self) -> Path:
        """A model-only file per checkpoint, ``checkpoints/model_<episodes>.pt`` (for the
        learning-progress figures and for shipping a policy)."""
        path = self.snapshot_path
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
        load_weights(self.model, ckpt.model, path)
        try:
            self.optimizer.load_state_dict(ckpt.optimizer)
            self.buffer.load_arrays(ckpt.buffer)
        except (RuntimeError, ValueError, KeyError) as err:
            first = str(err).strip().splitlines()[0]
            raise CheckpointError(f"corrupt checkpoint {path}: {first}") from None
        restore_rng(ckpt.rng, self.rng, self.planner_gen)
        self.counters = dict(ckpt.counters)
        self.saved_at = self.counters["episodes"]
        if self.archive is not None:
            if ckpt.archive is None:
                raise CheckpointError(f"checkpoint {path} holds no archive, which this run's "
                                      "loop.archive_prob needs")
            self.archive.load(ckpt.archive)
