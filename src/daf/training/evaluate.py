"""Evaluation without exploration on fixed held-out seeds, success rate per task."""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from daf.envs.base import SkillEnv
from daf.models.world_model import DAFModel, LatentModel, build_model
from daf.planning.config import PlannerConfig
from daf.planning.policy import Planner, PlannerPolicy
from daf.planning.shooting import ShootingPlanner
from daf.training.buffer import Episode
from daf.training.checkpoint import PolicyFile, load_policy, load_weights
from daf.training.collector import Collector, SerialCollector
from daf.training.config import ConfigError, eval_planner_config
from daf.training.envs import check_same_env, make_env
from daf.training.seeds import VALIDATION


@dataclass(frozen=True)
class EvalResult:
    """Success rate per task over the same seeds for every task."""

    success: dict[str, float]
    episodes: int
    """Episodes per task."""
    seed: int
    """First seed; episode j of every task uses seed ``seed + j``."""
    episode_success: dict[str, tuple[bool, ...]] = field(default_factory=dict)
    """Per task, whether each episode succeeded, in seed order."""
    model_episodes: int | None = None
    """Collected training episodes of the evaluated model (where it was read from a file)."""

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
    collector: Collector | None = None, progress: Callable[[Episode], object] | None = None,
) -> EvalResult:
    """The evaluation protocol (greedy MPC, fixed held-out seeds, one planner generator
    seeded with ``seed`` per task) with any method's planner; ``progress`` is told of each
    episode as it ends."""
    collector = collector or SerialCollector(env, record_goal_step=False)
    seeds = [seed + j for j in range(episodes)]
    success, per_episode = {}, {}
    told = {} if progress is None else {"progress": progress}
    for task in tasks:
        policy = PlannerPolicy(planner, env.library, torch.Generator().manual_seed(seed))
        eps = collector.collect(policy, seeds, task=task, **told)
        per_episode[task] = tuple(bool(e.success) for e in eps)
        success[task] = float(np.mean(per_episode[task])) if eps else 0.0
    return EvalResult(success=success, episodes=episodes, seed=seed,
                      episode_success=per_episode)


SHOOTING_ONLY = ("length_penalty", "param_proposal")
"""Planner fields only DAF's shooting planner reads: overriding one for a GC-PlaNet
checkpoint is refused rather than silently ignored."""


def evaluate_checkpoint(path: Path, episodes: int, seed: int,
                        planner_overrides: Mapping[str, Any] | None = None,
                        tasks: Sequence[str] | None = None,
                        progress: Callable[[Episode], object] | None = None) -> EvalResult:
    """Success per task of the model in checkpoint ``path`` on seeds ``seed..seed+episodes-1``.

    ``path`` is a full training checkpoint or a model-only policy file, of either method
    (DAF plans with :class:`ShootingPlanner`, GC-PlaNet with its return planner).
    ``planner_overrides`` replace fields of the run's evaluation planner config
    (:func:`eval_planner_config`; a planner ablation on a fixed model). ``tasks`` picks
    some of the run's tasks (default: all of them).
    """
    from daf.planning.methods import make_planner

    ckpt = load_policy(path)
    planner_cfg = replace(eval_planner_config(ckpt.config), **dict(planner_overrides or {}))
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
        check_same_env(f"checkpoint {path}", ckpt.library, ckpt.obs_shape, env,
                       ckpt.config.env.domain)
        run_tasks = task_members(env, ckpt.config.env.task)
        if tasks:
            unknown = [t for t in tasks if t not in run_tasks]
            if unknown:
                raise ConfigError(f"task {unknown[0]!r} is not one of this run's tasks; "
                                  f"allowed: {', '.join(run_tasks)}")
            run_tasks = tuple(dict.fromkeys(tasks))
        planner = make_planner(ckpt.config.method, load_model(ckpt, path), env.library,
                               planner_cfg)
        result = evaluate_planner(planner, env, run_tasks, episodes, seed, progress=progress)
        return replace(result, model_episodes=ckpt.episodes)
    finally:
        env.close()


@dataclass(frozen=True)
class EpisodeTrace:
    """One greedy MPC episode, step by step (what the failure probes class)."""

    seed: int
    task: str
    skills: tuple[str, ...]
    """The executed skills' names, e.g. ``grasp(mug)``."""
    feasible: tuple[bool, ...]
    cells: tuple[tuple[int, ...], ...]
    """The env's exploration cell before the first step and after every step (one more
    than ``skills``); empty where the env defines no cells."""
    success: bool

    def marked_skills(self) -> list[str]:
        """The skills executed, infeasible attempts marked ``(x)``."""
        return [s + ("" if ok else "(x)") for s, ok in zip(self.skills, self.feasible,
                                                           strict=True)]


def trace_episodes(path: Path, episodes: int, seed: int = VALIDATION.first,
                   task: str | None = None) -> list[EpisodeTrace]:
    """Greedy MPC episodes of the model in ``path`` with its own planner and env, on seeds
    ``seed..seed+episodes-1`` of ``task`` (default: the run's task or mixture), one planner
    generator seeded with ``seed`` for them all, as :func:`evaluate_planner` runs a task."""
    from daf.planning.methods import make_planner

    ckpt = load_policy(path)
    env = make_env(ckpt.config.env)
    try:
        check_same_env(f"checkpoint {path}", ckpt.library, ckpt.obs_shape, env,
                       ckpt.config.env.domain)
        lib = env.library
        planner = make_planner(ckpt.config.method, load_model(ckpt, path), lib,
                               ckpt.config.planner)
        policy = PlannerPolicy(planner, lib, torch.Generator().manual_seed(seed))
        out = []
        for j in range(episodes):
            obs, info = env.reset(seed=seed + j, options={"task": task} if task else None)
            cell = env.exploration_cell()
            cells = [] if cell is None else [cell]
            skills, feasible, done = [], [], False
            while not done:
                action = policy(obs)
                obs, _, terminated, truncated, info = env.step(
                    {"skill": action["skill"], "params": action["params"]})
                done = terminated or truncated
                skills.append(lib.skills[int(action["skill"])].name)
                feasible.append(bool(info["feasible"]))
                cell = env.exploration_cell()
                if cell is not None:
                    cells.append(cell)
            out.append(EpisodeTrace(seed + j, env.task, tuple(skills), tuple(feasible),
                                    tuple(cells), bool(info["success"])))
        return out
    finally:
        env.close()


def write_classes(
    model: Path, traces: Sequence[EpisodeTrace],
    classify: Callable[[list[tuple[int, ...]], bool], str], out: Path | None = None,
) -> Counter[str]:
    """Class each traced episode by ``classify(cells, success)`` (a failure probe's stages),
    print one line per episode (class, steps, skills) and the counts, and write them with
    the traces as JSON to ``out`` if given."""
    classes: Counter[str] = Counter()
    rows = []
    for j, e in enumerate(traces):
        kind = classify(list(e.cells), e.success)
        classes[kind] += 1
        marked = e.marked_skills()
        rows.append({"seed": e.seed, "class": kind, "steps": len(e.skills), "skills": marked,
                     "cells": [list(c) for c in e.cells]})
        print(f"episode {j}: {kind}, {len(e.skills)} steps: {' '.join(marked)}", flush=True)
    print(f"{model}: {len(traces)} episodes: "
          + ", ".join(f"{k} {v}" for k, v in classes.most_common()))
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps({"model": str(model), "classes": dict(classes),
                                   "episodes": rows}, indent=1) + "\n")
    return classes


def load_model(source: Path | PolicyFile, path: Path | None = None) -> DAFModel:
    """The DAF model stored in a checkpoint or policy file, in eval mode; ``source`` is its
    path or the file already read with :func:`load_policy` (``path`` naming that file in
    errors)."""
    ckpt = source if isinstance(source, PolicyFile) else load_policy(source)
    model = build_model(ckpt.library, ckpt.obs_shape, ckpt.config.model, ckpt.state_dim)
    load_weights(model, ckpt.model,
                 source if isinstance(source, Path) else path or Path("<model file>"))
    model.eval()
    return model
