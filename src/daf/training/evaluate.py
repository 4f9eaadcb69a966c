"""Evaluation without exploration on fixed held-out seeds, success rate per task."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from daf.envs.base import SkillEnv
from daf.models.ensemble import DAFEnsemble, build_model
from daf.models.world_model import DAFModel, LatentModel
from daf.planning.config import PlannerConfig
from daf.planning.policy import Planner, PlannerPolicy
from daf.planning.shooting import ShootingPlanner
from daf.training.checkpoint import PolicyFile, load_policy
from daf.training.collector import Collector, SerialCollector
from daf.training.config import ConfigError
from daf.training.envs import make_env


@dataclass(frozen=True)
class EvalResult:
    """Success rate per task over the same seeds for every task."""

    success: dict[str, float]
    episodes: int
    """Episodes per task."""
    seed: int
    """First seed; episode j of every task uses seed ``seed + j``."""

    @property
    def mean(self) -> float:
        return float(np.mean(list(self.success.values())))

    def to_dict(self) -> dict[str, object]:
        return {"success": self.success, "mean_success": self.mean,
                "episodes_per_task": self.episodes, "seed": self.seed}


def task_members(env: SkillEnv, task: str) -> tuple[str, ...]:
    """The library tasks a task name (or mixture) stands for."""
    return tuple(env.task_mixtures.get(task, (task,)))


def evaluate(
    model: LatentModel,
    env: SkillEnv,
    planner_cfg: PlannerConfig,
    tasks: Sequence[str],
    episodes: int,
    seed: int,
    collector: Collector | None = None,
) -> EvalResult:
    """Success per task of the greedy MPC policy (no epsilon exploration).

    The planner's generator is seeded with ``seed`` so the result depends only on the model.
    """
    planner = ShootingPlanner(model, env.library, planner_cfg)
    return evaluate_planner(planner, env, tasks, episodes, seed, collector)


def evaluate_planner(
    planner: Planner, env: SkillEnv, tasks: Sequence[str], episodes: int, seed: int,
    collector: Collector | None = None,
) -> EvalResult:
    """The evaluation protocol (greedy MPC, fixed held-out seeds, one planner generator
    seeded with ``seed`` per task) with any method's planner."""
    collector = collector or SerialCollector(env, record_goal_step=False)
    seeds = [seed + j for j in range(episodes)]
    success = {}
    for task in tasks:
        policy = PlannerPolicy(planner, env.library, torch.Generator().manual_seed(seed))
        eps = collector.collect(policy, seeds, task=task)
        success[task] = float(np.mean([e.success for e in eps])) if eps else 0.0
    return EvalResult(success=success, episodes=episodes, seed=seed)


SHOOTING_ONLY = ("refine_iters", "selection", "selection_min_ratio", "length_penalty",
                 "first_step_gain")
"""Planner fields only DAF's shooting planner reads: overriding one for a GC-PlaNet
checkpoint is refused rather than silently ignored."""


def evaluate_checkpoint(path: Path, episodes: int, seed: int,
                        planner_overrides: Mapping[str, Any] | None = None,
                        tasks: Sequence[str] | None = None) -> EvalResult:
    """Success per task of the model in checkpoint ``path`` on seeds ``seed..seed+episodes-1``.

    ``path`` is a full training checkpoint or a model-only policy file, of either method
    (DAF plans with :class:`ShootingPlanner`, GC-PlaNet with its return planner).
    ``planner_overrides`` replace fields of the run's planner config (a planner ablation on
    a fixed model). ``tasks`` picks some of the run's tasks (default: all of them).
    """
    from daf.planning.methods import make_planner

    ckpt = load_policy(path)
    planner_cfg = replace(ckpt.config.planner, **dict(planner_overrides or {}))
    try:
        planner_cfg.validate()
    except ValueError as err:
        raise ConfigError(str(err)) from None
    if ckpt.config.method != "daf":
        for name in SHOOTING_ONLY:
            if getattr(planner_cfg, name) != getattr(ckpt.config.planner, name):
                raise ConfigError(f"planner.{name} applies to DAF's shooting planner only; "
                                  f"this checkpoint is {ckpt.config.method!r}")
    env = make_env(ckpt.config.env)
    try:
        run_tasks = task_members(env, ckpt.config.env.task)
        if tasks:
            unknown = [t for t in tasks if t not in run_tasks]
            if unknown:
                raise ConfigError(f"task {unknown[0]!r} is not one of this run's tasks; "
                                  f"allowed: {', '.join(run_tasks)}")
            run_tasks = tuple(dict.fromkeys(tasks))
        planner = make_planner(ckpt.config.method, load_model(ckpt), env.library, planner_cfg)
        return evaluate_planner(planner, env, run_tasks, episodes, seed)
    finally:
        env.close()


def load_model(source: Path | PolicyFile) -> DAFModel | DAFEnsemble:
    """The DAF model (or ensemble) stored in a checkpoint or policy file, in eval mode;
    ``source`` is its path or the file already read with :func:`load_policy`."""
    ckpt = source if isinstance(source, PolicyFile) else load_policy(source)
    model = build_model(ckpt.library, ckpt.obs_shape, ckpt.config.model)
    model.load_state_dict(ckpt.model)
    model.eval()
    return model
