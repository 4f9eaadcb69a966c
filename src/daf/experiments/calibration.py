"""Calibration of DAF's predicted plan-completion probability.

Pairs (prediction, outcome) are collected by running the greedy MPC policy of a snapshot
(no exploration) on held-out seeds. At every decision t of an episode the planner chooses a
goal-directed plan p_t = ((pi_1, theta_1), ..., (g, theta_g)) with predicted completion
probability C_hat(p_t) (Eq. 6, the ``score`` of the chosen plan, from the current state);
that is the prediction. The outcome is whether p_t *completes* (Eq. 5): executed open loop
from the same state, every one of its steps, the goal skill last, is feasible when its turn
comes (``env.is_feasible`` before each step; a step is executed only if feasible, and the
first infeasible step ends the check with outcome 0). The check runs in a second env
brought to the same state by resetting it with the episode's seed and task and replaying
the episode's actions so far (the envs are deterministic given seed and actions), so the
episode itself continues undisturbed: MPC executes only the first step and replans.
Episode termination and the step budget are ignored while checking a plan.

The reliability diagram bins predictions into ``bins`` equal-width bins on [0, 1] (the last
bin closed) and plots, per non-empty bin, the observed completion rate against the mean
prediction; the expected calibration error is

    ECE = sum_b (n_b / n) |mean prediction_b - completion rate_b|.

GC-PlaNet predicts returns, not completion probabilities, so only DAF snapshots apply.

The JSON keeps every (prediction, outcome) pair and the key they were collected under (the
settings and the snapshot's SHA-256, :mod:`daf.experiments.derived`), so the diagram is
redrawn from it without replaying episodes while the key matches.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from daf.envs.base import SkillEnv
from daf.errors import DafError
from daf.experiments.derived import atomic_write, cache_key, save_figure
from daf.models.world_model import obs_array
from daf.planning.shooting import Plan, ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.envs import make_env
from daf.training.evaluate import load_model, task_members
from daf.training.seeds import CALIBRATION

log = logging.getLogger(__name__)
CACHE_FORMAT = 1


@dataclass(frozen=True)
class CalibrationConfig:
    """What the calibration run covers."""

    episodes: int = 5
    """Greedy episodes per task."""
    seed: int = CALIBRATION.first
    """First env seed: the calibration seeds (``daf.training.seeds``), held out from
    training, validation and test."""
    bins: int = 10
    """Equal-width bins of the reliability diagram."""
    tasks: tuple[str, ...] = ()
    """Tasks to run (default: the snapshot's training task members)."""


@dataclass(frozen=True)
class Reliability:
    """Per-bin statistics and the ECE of (prediction, outcome) pairs."""

    edges: np.ndarray
    """``(bins + 1,)`` bin edges on [0, 1]."""
    counts: np.ndarray
    """``(bins,)`` pairs per bin."""
    mean_prediction: np.ndarray
    """``(bins,)`` mean prediction per bin (NaN where empty)."""
    completion_rate: np.ndarray
    """``(bins,)`` observed outcome rate per bin (NaN where empty)."""
    ece: float

    def to_dict(self) -> dict[str, Any]:
        def clean(a: np.ndarray) -> list[float | None]:
            return [None if np.isnan(v) else float(v) for v in a]

        return {"ece": self.ece, "pairs": int(self.counts.sum()),
                "edges": [float(e) for e in self.edges], "counts": self.counts.tolist(),
                "mean_prediction": clean(self.mean_prediction),
                "completion_rate": clean(self.completion_rate)}


def reliability(predictions: np.ndarray, outcomes: np.ndarray, bins: int = 10) -> Reliability:
    """Bin ``predictions`` in [0, 1] and compare with binary ``outcomes`` (same shape)."""
    p = np.asarray(predictions, dtype=np.float64)
    o = np.asarray(outcomes, dtype=np.float64)
    if p.shape != o.shape or p.ndim != 1 or p.size == 0:
        raise ValueError("predictions and outcomes must be non-empty 1-D arrays of one length")
    if np.any((p < 0) | (p > 1)):
        raise ValueError("predictions must lie in [0, 1]")
    edges = np.linspace(0.0, 1.0, bins + 1)
    idx = np.clip(np.searchsorted(edges, p, side="right") - 1, 0, bins - 1)  # (n,)
    counts = np.bincount(idx, minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_p = np.bincount(idx, weights=p, minlength=bins) / counts
        rate = np.bincount(idx, weights=o, minlength=bins) / counts
    gap = np.where(counts > 0, np.abs(np.nan_to_num(mean_p) - np.nan_to_num(rate)), 0.0)
    ece = float(np.sum(counts / p.size * gap))
    return Reliability(edges, counts, mean_p, rate, ece)


def plan_completes(
    checker: SkillEnv, seed: int, task: str, history: Sequence[dict[str, Any]], plan: Plan
) -> bool:
    """Whether every step of ``plan`` is feasible in turn from the state that ``history``
    (the episode's actions so far) reaches from ``reset(seed, task)``."""
    if plan.all_params is None:
        raise ValueError("the plan does not record the parameters of its steps")
    checker.reset(seed=seed, options={"task": task})
    for action in history:
        checker.step(action)
    for skill, params in zip(plan.skills, plan.all_params, strict=True):
        action = {"skill": int(skill), "params": params}
        if not checker.is_feasible(action):
            return False
        checker.step(action)
    return True


def collect_pairs(path: Path, cfg: CalibrationConfig) -> tuple[np.ndarray, np.ndarray]:
    """(predictions, outcomes) of every decision of the greedy planner of snapshot ``path``."""
    pol = load_policy(path)
    if pol.config.method != "daf":
        raise DafError(f"calibration needs a DAF snapshot (completion probabilities); "
                       f"{path} is {pol.config.method!r}")
    model = load_model(pol)
    env, checker = make_env(pol.config.env), make_env(pol.config.env)
    planner = ShootingPlanner(model, env.library, pol.config.planner)
    preds, outs = [], []
    try:
        for task in cfg.tasks or task_members(env, pol.config.env.task):
            gen = torch.Generator().manual_seed(cfg.seed)
            goal = env.library.goal_skill(task)
            for seed in range(cfg.seed, cfg.seed + cfg.episodes):
                obs, _ = env.reset(seed=seed, options={"task": task})
                history: list[dict[str, Any]] = []
                done = False
                while not done:
                    plan = planner.plan(obs_array(obs), goal, gen)
                    preds.append(plan.score)
                    outs.append(float(plan_completes(checker, seed, task, history, plan)))
                    action = {"skill": plan.skill, "params": plan.params}
                    obs, _, terminated, truncated, _ = env.step(action)
                    history.append(action)
                    done = terminated or truncated
    finally:
        env.close()
        checker.close()
    return np.asarray(preds), np.asarray(outs)


def bootstrap_ece(
    predictions: np.ndarray, outcomes: np.ndarray, bins: int = 10, draws: int = 1000,
    seed: int = 0, level: float = 0.95,
) -> tuple[float, float]:
    """A percentile bootstrap interval of the ECE: ``draws`` resamples of the pairs with
    replacement (how much the ECE of this many pairs moves by chance alone)."""
    rng = np.random.default_rng(seed)
    n = len(predictions)
    eces = [reliability(predictions[idx], outcomes[idx], bins).ece
            for idx in (rng.integers(0, n, n) for _ in range(draws))]
    lo, hi = np.quantile(eces, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def draw_reliability(rel: Reliability, title: str, out_png: Path) -> None:
    """The reliability diagram of ``rel`` as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bins = len(rel.counts)
    fig, ax = plt.subplots(figsize=(4.0, 4.0))
    centres = 0.5 * (rel.edges[:-1] + rel.edges[1:])
    filled = rel.counts > 0
    ax.bar(centres[filled], rel.completion_rate[filled], width=1.0 / bins, alpha=0.6,
           edgecolor="k", label="observed completion rate")
    ax.plot(rel.mean_prediction[filled], rel.completion_rate[filled], "o", color="C3",
            label="(mean prediction, rate)")
    ax.plot([0, 1], [0, 1], "k--", lw=1, label="perfect calibration")
    for c, n, r in zip(centres[filled], rel.counts[filled], rel.completion_rate[filled],
                       strict=True):
        ax.annotate(str(int(n)), (c, r), ha="center", va="bottom", fontsize=7)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("predicted plan-completion probability")
    ax.set_ylabel("observed completion rate")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    save_figure(fig, out_png, dpi=120)
    plt.close(fig)


def _cached_pairs(out_json: Path, key: str) -> tuple[np.ndarray, np.ndarray] | None:
    """The pairs stored in ``out_json`` if collected under ``key``; None otherwise."""
    if not out_json.is_file():
        return None
    try:
        record = json.loads(out_json.read_text())
        if json.dumps(record.get("key"), sort_keys=True) != key:
            return None
        preds = np.asarray(record["predictions"], dtype=np.float64)
        outs = np.asarray(record["outcomes"], dtype=np.float64)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
        log.warning("ignoring unreadable calibration record %s (%s); recomputing", out_json, err)
        return None
    if preds.shape != outs.shape or preds.ndim != 1 or preds.size == 0:
        return None
    return preds, outs


def calibration_figure(
    path: Path, out_png: Path, out_json: Path, cfg: CalibrationConfig | None = None,
    recompute: bool = False,
) -> Reliability:
    """Reliability diagram (PNG) and ECE with the bins and the pairs (JSON) of DAF snapshot
    ``path``; the pairs already in ``out_json`` are reused when they were collected from this
    snapshot file with these settings (unless ``recompute``)."""
    cfg = cfg or CalibrationConfig()
    key = cache_key({"format": CACHE_FORMAT, "calibration": asdict(cfg)}, {"snapshot": [path]})
    cached = None if recompute else _cached_pairs(out_json, key)
    preds, outs = cached if cached is not None else collect_pairs(path, cfg)
    rel = reliability(preds, outs, cfg.bins)
    episodes = load_policy(path).episodes
    draw_reliability(rel, _title(rel, episodes), out_png)
    record = {"snapshot": path.name, "episodes": episodes, "config": {
        "episodes_per_task": cfg.episodes, "seed": cfg.seed, "bins": cfg.bins,
        "tasks": list(cfg.tasks)}, **rel.to_dict(), "key": json.loads(key),
        "predictions": [float(v) for v in preds], "outcomes": [float(v) for v in outs]}
    atomic_write(out_json, json.dumps(record, indent=2) + "\n")
    return rel


def _title(rel: Reliability, episodes: int) -> str:
    return f"DAF at {episodes} ep.: ECE {rel.ece:.3f} ({int(rel.counts.sum())} plans)"


def redraw_calibration(out_json: Path, out_png: Path) -> Reliability:
    """Draw the reliability diagram of the pairs in ``out_json`` (written by
    :func:`calibration_figure`) to ``out_png``, reading no snapshot."""
    try:
        record = json.loads(out_json.read_text())
        preds = np.asarray(record["predictions"], dtype=np.float64)
        outs = np.asarray(record["outcomes"], dtype=np.float64)
        rel = reliability(preds, outs, int(record["config"]["bins"]))
        episodes = int(record["episodes"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
        raise DafError(f"unreadable calibration record {out_json} ({err}); recompute it with "
                       "--recompute --runs DIR") from None
    draw_reliability(rel, _title(rel, episodes), out_png)
    return rel
