"""GC-PlaNet, the paper's reward-based baseline, assembled from the shared parts.

The paper's GC-PlaNet is PlaNet with its reward model conditioned on a task id, without
the observation model and the stochastic state, every other choice matched to DAF. Here:

* model: :class:`~daf.models.DAFModel` with ``ModelConfig.reward_head=True`` (the same f_enc,
  deterministic f_trans and f_pi as DAF; f_A exists but is not trained);
* objective: :func:`~daf.training.overshooting.gc_planet_loss`, the reward BCE along the
  same overshooting rollouts plus the same f_pi likelihood (how rewards are read from the
  replay buffer is documented in :mod:`daf.training.overshooting`);
* planner: :class:`~daf.planning.returns.ReturnPlanner`, DAF's sampler (same N, H, f_pi
  mixture, uniform theta) scored by predicted return;
* run: ``RunConfig.method="gc-planet"`` (presets ``tool-use-gcplanet``, ``stack-gcplanet``,
  ``synthetic-gcplanet``) behind the same training loop, data budget and exploration.
"""

from __future__ import annotations

from pathlib import Path

from daf.planning.methods import make_planner
from daf.training.checkpoint import load_policy
from daf.training.envs import make_env
from daf.training.evaluate import EvalResult, load_model, task_members
from daf.training.loop import evaluate_planner


def evaluate_snapshot(path: Path, episodes: int, seed: int) -> EvalResult:
    """:func:`~daf.training.evaluate.evaluate_checkpoint` for a run of either method: the
    planner is the one the run's ``method`` plans with."""
    ckpt = load_policy(path)
    env = make_env(ckpt.config.env)
    try:
        planner = make_planner(ckpt.config.method, load_model(path), env.library,
                               ckpt.config.planner)
        tasks = task_members(env, ckpt.config.env.task)
        return evaluate_planner(planner, env, tasks, episodes, seed)
    finally:
        env.close()
