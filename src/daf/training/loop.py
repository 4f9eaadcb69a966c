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
uninterrupted run does. A run folder is locked by the process training in it
(:func:`~daf.training.runfolder.run_lock`); a loss or weight that becomes non-finite stops
the run (:class:`TrainingDiverged`) with the last checkpoint as it was.

The learner touches the env only through the :class:`Collector` (reset, step,
``is_feasible``) and ``env.library``; it works on any :class:`SkillEnv`.
"""

from __future__ import annotations

import errno
import json
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from daf.envs.base import SkillEnv
from daf.errors import DafError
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
    load_checkpoint,
    load_policy,
    load_weights,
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
    config_differences,
    config_from_dict,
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
from daf.training.logger import TB_DIR, ScalarLogger, clear_logs
from daf.training.overshooting import TensorBatch, gc_planet_loss, overshooting_loss
from daf.training.runfolder import (
    atomic_write_text,
    remove_temporaries,
    run_lock,
    write_error,
)

WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO)
"""The errors of writing a run's files that end a run in one line."""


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
        self.saved_at: int | None = None
        """Episodes of the run's last checkpoint written or restored (None: none yet)."""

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
        """Write the model snapshot of this episode count, then the checkpoint: a kill
        between the two leaves the previous checkpoint, which replays to both."""
        self.save_model_snapshot()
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
        self.saved_at = self.counters["episodes"]
        return self.checkpoint_path

    @property
    def snapshot_path(self) -> Path:
        """``checkpoints/model_<episodes>.pt`` of the current episode count."""
        return self.run_dir / CHECKPOINT_DIR / f"model_{self.counters['episodes']:06d}.pt"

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
        for name, weight in self._named_weights():
            if not bool(torch.isfinite(weight).all()):
                self._diverged(f"weight {name} became non-finite",
                               self.counters["updates"])
        return {key: value / o.updates_per_iter for key, value in sums.items()}

    def _update_step(self, sums: dict[str, float]) -> None:
        """One gradient step on a minibatch; adds each loss term to ``sums``."""
        o = self.cfg.optim
        total, parts = self._loss(self.model, self._sample_batch())
        for key, value in parts.items():
            sums[key] = sums.get(key, 0.0) + float(value.detach())
        loss = float(total.detach())
        if not math.isfinite(loss):
            self._diverged(f"the loss became {loss}", self.counters["updates"] + 1)
        self.optimizer.zero_grad(set_to_none=True)
        total.backward()  # type: ignore[no-untyped-call]
        torch.nn.utils.clip_grad_norm_(self.model.parameters(), o.grad_clip)
        self.optimizer.step()

    def _named_weights(self) -> Iterator[tuple[str, torch.Tensor]]:
        yield from self.model.named_parameters()

    def _diverged(self, what: str, update: int) -> None:
        """Raise :class:`TrainingDiverged`: ``what`` happened at the ``update``-th update."""
        kept = (f"the last checkpoint, {self.checkpoint_path} at episode {self.saved_at}, "
                "is kept" if self.saved_at is not None else "no checkpoint was written")
        raise TrainingDiverged(
            f"training stopped: {what} at update {update} (episode "
            f"{self.counters['episodes']}); {kept}; lower optim.lr or optim.grad_clip")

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
                    logger.flush()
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


RUN_FILES = (CONFIG_FILE, CHECKPOINT_DIR, TB_DIR, "seed.csv", "train.csv", "eval.csv")
"""What a run writes in its folder; a folder holding any of them holds a run."""


def _leftovers(run_dir: Path) -> list[str]:
    return [name for name in RUN_FILES if (run_dir / name).exists()]


def read_run_config(run_dir: Path) -> RunConfig:
    """The config a run folder's ``config.json`` holds; raises :class:`CheckpointError`
    in one line if it is not a daf run config."""
    path = run_dir / CONFIG_FILE
    try:
        data = json.loads(path.read_text())
        if not isinstance(data, dict):
            raise ValueError(f"a JSON {type(data).__name__}, not an object")
        return config_from_dict(data)
    except (OSError, UnicodeDecodeError, ValueError, TypeError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise CheckpointError(f"{path} is not a daf run config ({first}); it is written by "
                              "daf train and must not be edited") from None


def _write_config(cfg: RunConfig, run_dir: Path) -> None:
    atomic_write_text(run_dir / CONFIG_FILE, json.dumps(config_to_dict(cfg), indent=2) + "\n")


def _new_trainer(cfg: RunConfig, run_dir: Path, env: SkillEnv | None = None) -> Trainer:
    """The trainer of a run started afresh (``cfg.init_from``'s weights loaded); ``env``:
    an env object to train in instead of building ``cfg.env`` (the trainer's config then
    records the env's spec, :func:`env_config_of`)."""
    trainer = Trainer(cfg, run_dir, env=env)
    if cfg.init_from is not None:  # a resumed run has these weights in its checkpoint
        trainer.init_weights(Path(cfg.init_from))
    return trainer


def _start(trainer: Trainer, stop_after: int | None, threads: int | None) -> TrainSummary:
    """Run ``trainer`` from its start in its folder (locked, without checkpoint or logs)."""
    _write_config(trainer.cfg, trainer.run_dir)
    return _running(lambda: trainer.run(stop_after=stop_after, threads=threads),
                    trainer.run_dir)


def _running(run: Callable[[], TrainSummary], run_dir: Path) -> TrainSummary:
    """``run()``, an OSError of writing into ``run_dir`` (a full disk, a folder made
    read-only) ending in one line."""
    try:
        return run()
    except OSError as err:
        if err.errno not in WRITE_ERRNOS:
            raise
        raise write_error(Path(err.filename) if err.filename else run_dir, err) from None


def train(cfg: RunConfig, run_dir: Path, stop_after: int | None = None,
          threads: int | None = None, env: SkillEnv | None = None) -> TrainSummary:
    """Start a new run in ``run_dir`` (created; must hold no run, nor what one leaves);
    ``threads`` as in :meth:`Trainer.run`; ``env`` as in :func:`_new_trainer`."""
    validate(cfg)
    trainer = _new_trainer(cfg, run_dir, env)
    with run_lock(run_dir):
        _refuse_occupied(trainer.cfg, run_dir)
        return _start(trainer, stop_after, threads)


def _refuse_occupied(cfg: RunConfig, run_dir: Path) -> None:
    """Raise :class:`ConfigError` if ``run_dir`` holds a run or files one leaves."""
    if (run_dir / CONFIG_FILE).exists():
        try:
            same = read_run_config(run_dir) == cfg
        except CheckpointError:
            same = False
        which = "" if same else " of another config"
        raise ConfigError(f"run folder {run_dir} already holds a run{which}; resume it with "
                          "daf train --resume or pick a new folder")
    found = _leftovers(run_dir)
    if found:
        raise ConfigError(f"run folder {run_dir} holds files of another run "
                          f"({', '.join(found)}) but no {CONFIG_FILE}; pick an empty "
                          "or new folder")


def resume(run_dir: Path, stop_after: int | None = None, threads: int | None = None,
           total_episodes: int | None = None, env: SkillEnv | None = None) -> TrainSummary:
    """Continue the run in ``run_dir`` from its latest checkpoint; ``threads`` as in
    :meth:`Trainer.run` (a run resumed on another thread count need not be
    bit-identical to one that never stopped: sums may be reduced in another order).

    ``config.json`` must hold the checkpoint's config (its ``loop.total_episodes`` may be
    larger: an extension not checkpointed yet). ``total_episodes`` extends the run's
    budget ``loop.total_episodes``; the extended run trains as one started with that
    budget. A run killed before its first checkpoint starts over from ``config.json``.
    ``env``: the env object the run was started with from Python, if any.
    """
    if not (run_dir / CONFIG_FILE).is_file():
        raise CheckpointError(f"{run_dir} is not a daf run folder (no {CONFIG_FILE}); "
                              "pass a folder created by daf train")
    with run_lock(run_dir):
        remove_temporaries(run_dir)
        cfg = read_run_config(run_dir)
        path = run_dir / CHECKPOINT_DIR / LATEST
        if not path.is_file():  # killed before its first checkpoint: start over
            if total_episodes is not None:
                cfg = _with_budget(cfg, total_episodes)
            validate(cfg)
            trainer = _new_trainer(cfg, run_dir, env)
            clear_logs(run_dir)
            for snapshot in (run_dir / CHECKPOINT_DIR).glob("model_*.pt"):
                snapshot.unlink()
            return _start(trainer, stop_after, threads)
        ckpt = load_checkpoint(path)
        budget = _checked_budget(cfg, ckpt.config, run_dir)
        if total_episodes is not None:
            budget = _extended_budget(ckpt, total_episodes, run_dir)
        run_cfg = _with_budget(ckpt.config, budget)
        trainer = Trainer(run_cfg, run_dir, env=env)
        trainer.restore(ckpt, path)
        if run_cfg.loop.eval_every == 0:  # evaluated at the end, the end moved
            trainer.counters["next_eval"] = budget
        if run_cfg != cfg:
            _write_config(run_cfg, run_dir)
        if not trainer.snapshot_path.is_file():  # killed as it wrote them, or deleted
            trainer.save_model_snapshot()
        return _running(lambda: trainer.run(stop_after=stop_after, threads=threads), run_dir)


def _checked_budget(cfg: RunConfig, ckpt_cfg: RunConfig, run_dir: Path) -> int:
    """``config.json``'s budget, once its config is checked to be the checkpoint's with
    at most a larger ``loop.total_episodes``."""
    differ = config_differences(cfg, ckpt_cfg)
    if differ and (differ != ["loop.total_episodes"]
                   or cfg.loop.total_episodes < ckpt_cfg.loop.total_episodes):
        raise CheckpointError(f"{run_dir / CONFIG_FILE} does not hold the config of the "
                              f"run's checkpoint {CHECKPOINT_DIR}/{LATEST} (they differ in "
                              f"{', '.join(differ[:3])}); restore the run's own config.json")
    return cfg.loop.total_episodes


def _extended_budget(ckpt: Checkpoint, total: int, run_dir: Path) -> int:
    """``total`` as the new budget of the checkpointed run, checked: at least the run's
    own, and reachable as an uninterrupted run with that budget would reach it."""
    loop, done = ckpt.config.loop, ckpt.counters["episodes"]
    if isinstance(total, bool) or not isinstance(total, int) or total < loop.total_episodes:
        raise ConfigError(f"--config.loop.total-episodes can only extend a resumed run: give "
                          f"at least its budget {loop.total_episodes}, got {total!r}")
    if total > loop.total_episodes and (done - loop.seed_episodes) % loop.rollouts_per_iter:
        raise ConfigError(
            f"run {run_dir} cannot be extended: its last iteration was cut short at "
            f"{done} episodes (loop.total_episodes {loop.total_episodes} is not "
            f"loop.seed_episodes {loop.seed_episodes} plus a multiple of "
            f"loop.rollouts_per_iter {loop.rollouts_per_iter})")
    return total


def _with_budget(cfg: RunConfig, total: int) -> RunConfig:
    """``cfg`` with the budget ``total``, checked to be at least its own."""
    if total == cfg.loop.total_episodes:
        return cfg
    if isinstance(total, bool) or not isinstance(total, int) or total < cfg.loop.total_episodes:
        raise ConfigError(f"--config.loop.total-episodes can only extend a resumed run: give "
                          f"at least its budget {cfg.loop.total_episodes}, got {total!r}")
    return replace(cfg, loop=replace(cfg.loop, total_episodes=total))


def resume_budget(config: RunConfig, named: RunConfig, out: Path | None) -> int | None:
    """The budget ``daf train --resume`` extends the run to: ``config`` (the command's, the
    named configuration ``named`` with the command's overrides) may differ from ``named``
    in ``loop.total_episodes`` alone (None when it does not); any other override, or an
    ``--out`` beside ``--resume``, raises :class:`ConfigError` naming it."""
    if out is not None:
        raise ConfigError("--out does not apply to --resume, which continues the run in "
                          "its own folder")
    differ = config_differences(config, named)
    other = [name for name in differ if name != "loop.total_episodes"]
    if other:
        flag = "--config." + other[0].replace("_", "-")
        raise ConfigError(f"{flag} cannot change a resumed run, which keeps its own config; "
                          "only --config.loop.total-episodes (a larger budget) and --threads "
                          "apply to --resume")
    return config.loop.total_episodes if differ else None
