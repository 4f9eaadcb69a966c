"""Starting and resuming runs in their folders: ``daf train`` and ``daf train --resume``.

A run folder holds ``config.json``, the CSV logs, TensorBoard events and ``checkpoints/``;
it is locked by the process training in it (:func:`~daf.training.runfolder.run_lock`).
:func:`train` starts a run in a folder that holds none; :func:`resume` continues one from
its latest checkpoint (or starts it over when it was killed before its first), checking
``config.json`` against the checkpoint and extending the budget when asked.
"""

from __future__ import annotations

import errno
import json
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from daf.envs.base import SkillEnv
from daf.training.checkpoint import (
    CHECKPOINT_DIR,
    CONFIG_FILE,
    LATEST,
    Checkpoint,
    CheckpointError,
    load_checkpoint,
)
from daf.training.config import (
    ConfigError,
    RunConfig,
    config_differences,
    config_from_dict,
)
from daf.training.logger import TB_DIR, clear_logs
from daf.training.loop import Trainer, TrainSummary, write_run_config
from daf.training.runfolder import remove_temporaries, run_lock, write_error
from daf.training.validation import validate

WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO)
"""The errors of writing a run's files that end a run in one line."""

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
    write_run_config(trainer.cfg, trainer.run_dir)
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
            write_run_config(run_cfg, run_dir)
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
