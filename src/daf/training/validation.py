"""Checking a run configuration before any work starts: every field that cannot run is
refused with one line naming it and what is allowed."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping
from typing import Any

from daf.models.errors import ModelConfigError
from daf.planning.config import EXPLORE_SELECTIONS, PlannerConfigError
from daf.training.config import (
    GOAL_LABELS,
    MAX_PROBES,
    METHODS,
    MODEL_PARTS,
    SEED_LIMIT,
    ConfigError,
    RunConfig,
)
from daf.training.seeds import eval_seed_error


def _positive(section: str, obj: Any, names: tuple[str, ...], allow_zero: bool = False) -> None:
    for name in names:
        value = getattr(obj, name)
        low = 0 if allow_zero else 1
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            kind = "a non-negative" if allow_zero else "a positive"
            raise ConfigError(f"{section}.{name} must be {kind} int, got {value!r}")


def _daf_weight(cfg: RunConfig, name: str) -> float:
    """``cfg.optim.<name>``, the weight of a loss term beyond the paper, checked to be a
    number >= 0 and to be 0 unless the method is DAF."""
    w = getattr(cfg.optim, name)
    if isinstance(w, bool) or not isinstance(w, int | float) or not w >= 0:
        raise ConfigError(f"optim.{name} must be a number >= 0, got {w!r}")
    if w > 0 and cfg.method != "daf":
        raise ConfigError(f"optim.{name} applies to DAF only; this run's method is "
                          f"{cfg.method!r}")
    return float(w)


def _numbers(obj: Any, name: str) -> Iterator[tuple[str, float]]:
    """Every float of a config tree (dataclasses, mappings, sequences), with its dotted
    name (``optim.lr``, ``env.kwargs.noise``)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            yield from _numbers(getattr(obj, f.name), f"{name}.{f.name}" if name else f.name)
    elif isinstance(obj, Mapping):
        for key, value in obj.items():
            yield from _numbers(value, f"{name}.{key}")
    elif isinstance(obj, list | tuple):
        for i, value in enumerate(obj):
            yield from _numbers(value, f"{name}[{i}]")
    elif isinstance(obj, float):
        yield name, obj


def validate(cfg: RunConfig) -> None:
    """Raise :class:`ConfigError` naming the first field that cannot run."""
    for name, value in _numbers(cfg, ""):
        if not math.isfinite(value):
            raise ConfigError(f"{name} must be a finite number, got {value!r}")
    try:
        cfg.model.validate()
        cfg.planner.validate()
    except (ModelConfigError, PlannerConfigError) as err:
        raise ConfigError(str(err)) from None
    for name, value in (("seed", cfg.seed), ("loop.eval_seed", cfg.loop.eval_seed)):
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < SEED_LIMIT:
            raise ConfigError(f"{name} must be an int in [0, 2^32), got {value!r}")
    _positive("optim", cfg.optim, ("batch_size", "overshoot", "updates_per_iter"))
    for name in ("lr", "grad_clip"):
        if not getattr(cfg.optim, name) > 0:
            raise ConfigError(f"optim.{name} must be > 0, got {getattr(cfg.optim, name)!r}")
    if not cfg.optim.lr <= 1:
        raise ConfigError(f"optim.lr must be in (0, 1], got {cfg.optim.lr!r}")
    pg = cfg.optim.param_goal_weight
    if isinstance(pg, bool) or not isinstance(pg, int | float) or not 0 <= pg <= 1000:
        raise ConfigError(f"optim.param_goal_weight must be a number in [0, 1000], got {pg!r}")
    if pg > 0 and not (cfg.model.param_bins and cfg.loop.goal_labels == "every-step"):
        raise ConfigError("optim.param_goal_weight > 0 needs model.param_bins > 0 and "
                          f"loop.goal_labels='every-step'; got param_bins="
                          f"{cfg.model.param_bins} and goal_labels={cfg.loop.goal_labels!r}")
    r = _daf_weight(cfg, "reconstruction_weight")
    if (r > 0) != cfg.model.obs_decoder:
        raise ConfigError(
            "optim.reconstruction_weight > 0 and model.obs_decoder=True go together (the "
            f"decoder is trained by that term alone); got reconstruction_weight={r} and "
            f"obs_decoder={cfg.model.obs_decoder}")
    shift = cfg.optim.augment_shift
    if isinstance(shift, bool) or not isinstance(shift, int) or not 0 <= shift <= 16:
        raise ConfigError(f"optim.augment_shift must be a whole number of pixels in [0, 16], "
                          f"got {shift!r}")
    _positive("loop", cfg.loop, ("rollouts_per_iter", "total_episodes", "checkpoint_every",
                                 "buffer_capacity", "torch_threads"))
    _positive("loop", cfg.loop, ("seed_episodes", "eval_every", "eval_episodes"),
              allow_zero=True)
    overlap = eval_seed_error(cfg.loop.eval_seed, cfg.loop.eval_episodes)
    if overlap is not None:
        raise ConfigError(overlap)
    if cfg.loop.seed_episodes == 0:
        raise ConfigError("loop.seed_episodes must be >= 1: the first updates need data")
    if cfg.loop.seed_episodes >= cfg.loop.total_episodes:
        raise ConfigError(f"loop.seed_episodes ({cfg.loop.seed_episodes}) must be below "
                          f"loop.total_episodes ({cfg.loop.total_episodes}): the budget "
                          "must leave episodes for training")
    for name, allowed in (("explorer", ("affordance", "feasible-walk")),
                          ("unsure_explorer", ("", "affordance", "feasible-walk")),
                          ("seed_policy", ("random", "feasible-walk")),
                          ("explore_params", EXPLORE_SELECTIONS)):
        if getattr(cfg.loop, name) not in allowed:
            raise ConfigError(f"loop.{name} must be one of {', '.join(allowed)}, "
                              f"got {getattr(cfg.loop, name)!r}")
    _positive("loop", cfg.loop, ("walk_tries",))
    n_eval = cfg.loop.eval_num_samples
    if n_eval is not None and (isinstance(n_eval, bool) or not isinstance(n_eval, int)
                               or n_eval < 1):
        raise ConfigError(f"loop.eval_num_samples must be a positive int or None (the "
                          f"planner's num_samples), got {n_eval!r}")
    if cfg.loop.goal_labels not in GOAL_LABELS:
        raise ConfigError(f"loop.goal_labels must be one of {', '.join(GOAL_LABELS)}, "
                          f"got {cfg.loop.goal_labels!r}")
    for name in ("chain_prob", "lead_prob", "unsure_below", "unsure_epsilon", "archive_prob"):
        value = getattr(cfg.loop, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1:
            raise ConfigError(f"loop.{name} must be in [0, 1], got {value!r}")
    _positive("loop", cfg.loop, ("affordance_probes",), allow_zero=True)
    if cfg.loop.affordance_probes > MAX_PROBES:
        raise ConfigError(f"loop.affordance_probes must be at most {MAX_PROBES}, "
                          f"got {cfg.loop.affordance_probes}")
    if cfg.loop.affordance_probes > 0 and cfg.method != "daf":
        raise ConfigError(f"loop.affordance_probes applies to DAF only (f_A learns from them); "
                          f"this run's method is {cfg.method!r}")
    if not 0.0 <= cfg.loop.explore_epsilon <= 1.0:
        raise ConfigError(f"loop.explore_epsilon must be in [0, 1], got {cfg.loop.explore_epsilon}")
    unknown_parts = [p for p in cfg.init_fresh if p not in MODEL_PARTS]
    if unknown_parts:
        raise ConfigError(f"init_fresh names unknown model parts {unknown_parts}; "
                          f"allowed: {', '.join(MODEL_PARTS)}")
    if cfg.method not in METHODS:
        raise ConfigError(f"method must be one of {', '.join(METHODS)}, got {cfg.method!r}")
    if cfg.method == "gc-planet":
        if not cfg.model.reward_head:
            raise ConfigError("method='gc-planet' plans with the reward head: "
                              "set model.reward_head=True")
        if cfg.loop.goal_labels != "own":
            raise ConfigError("method='gc-planet' reads its sparse reward off the goal step "
                              "alone; use loop.goal_labels='own'")
        for name in ("explorer", "unsure_explorer"):
            if getattr(cfg.loop, name) == "affordance":
                raise ConfigError(f"method='gc-planet' does not train f_A, which "
                                  f"loop.{name}='affordance' uses; use 'feasible-walk'")
    if cfg.planner.param_proposal > 0 and not cfg.model.param_bins:
        raise ConfigError(f"planner.param_proposal={cfg.planner.param_proposal} draws theta "
                          "from the model's parameter proposal: set model.param_bins > 0")
    if cfg.model.param_bins and cfg.method == "gc-planet":
        raise ConfigError("model.param_bins applies to DAF only; GC-PlaNet's return planner "
                          "draws theta uniformly")
    if cfg.env.step_budget is not None and cfg.env.step_budget < 1:
        raise ConfigError(f"env.step_budget must be a positive int or None, "
                          f"got {cfg.env.step_budget}")


def check_horizon(cfg: RunConfig, skeleton_lengths: Mapping[str, int]) -> None:
    """Reject a planning horizon H shorter than a known ground-truth skeleton of a task."""
    for task, length in skeleton_lengths.items():
        if cfg.planner.horizon < length:
            raise ConfigError(
                f"planner.horizon={cfg.planner.horizon} is shorter than the {length}-step "
                f"skeleton of task {task!r}; use planner.horizon >= {length}"
            )
