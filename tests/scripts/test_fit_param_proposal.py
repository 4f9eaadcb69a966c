"""scripts/fit_param_proposal.py: f_theta fitted onto a trained run's model, the rest kept."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
from script_loader import load_script

from daf.training import train
from daf.training.checkpoint import load_checkpoint, save_policy
from daf.training.evaluate import evaluate_checkpoint, load_model
from daf.training.presets import preset


def test_fit_adds_a_fitted_param_proposal_and_keeps_every_trained_weight(
    tmp_path: Path,
) -> None:
    cfg = preset("synthetic-fast")
    cfg = replace(cfg, loop=replace(cfg.loop, seed_episodes=20, total_episodes=30,
                                    eval_every=1000, checkpoint_every=10))
    run = train(cfg, tmp_path / "run").run_dir
    path = run / "checkpoints" / "latest.pt"
    policy, losses = load_script("fit_param_proposal").fit(path, bins=8, updates=150,
                                                           share=0.9, log_every=0)
    assert policy.config.model.param_bins == 8 and policy.config.planner.param_proposal == 0.9
    trained = load_checkpoint(path).model
    for key, value in trained.items():
        assert torch.equal(policy.model[key], value), key
    assert any(k.startswith("param_proposal.") for k in policy.model)
    assert np.mean(losses[-20:]) < np.mean(losses[:20])
    out = tmp_path / "fitted.pt"
    save_policy(out, policy)
    assert load_model(out).param_bins == 8
    result = evaluate_checkpoint(out, episodes=2, seed=0)
    assert set(result.success) == {"chain"}
