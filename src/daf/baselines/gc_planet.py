"""GC-PlaNet, the paper's reward-based baseline, assembled from the shared parts.

The paper's GC-PlaNet is PlaNet with its reward model conditioned on a task id, without
the observation model and the stochastic state, every other choice matched to DAF. Here:

* model: :class:`~daf.models.DAFModel` with ``ModelConfig.reward_head=True`` (the same f_enc,
  deterministic f_trans and f_pi as DAF; f_A exists but is not trained);
* objective: :func:`~daf.training.overshooting.gc_planet_loss`, the reward BCE along the
  same overshooting rollouts plus the same f_pi likelihood (how rewards are read from the
  replay buffer is documented in :mod:`daf.training.overshooting`);
* planner: :class:`~daf.baselines.returns.ReturnPlanner`, DAF's sampler (same N, H, f_pi
  mixture, uniform theta) scored by predicted return;
* run: ``RunConfig.method="gc-planet"`` (presets ``tool-use-gcplanet``, ``stack-gcplanet``,
  ``synthetic-gcplanet``) behind the same training loop, data budget and exploration.
"""

from __future__ import annotations

from daf.training.evaluate import evaluate_checkpoint

evaluate_snapshot = evaluate_checkpoint
"""Evaluate a snapshot of either method (kept as the baseline's entry point)."""
