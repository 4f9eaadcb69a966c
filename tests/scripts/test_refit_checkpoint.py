"""scripts/refit_checkpoint.py: named parts start again from fresh seeded weights, the rest
keeps the run's."""

from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path

import torch
from script_loader import load_script

from daf.training import train
from daf.training.checkpoint import load_checkpoint
from daf.training.loop import Trainer
from daf.training.presets import preset


def test_refresh_parts_replaces_only_the_named_parts_with_seeded_weights(
    tmp_path: Path,
) -> None:
    cfg = preset("synthetic-fast")
    cfg = replace(cfg, loop=replace(cfg.loop, seed_episodes=20, total_episodes=30,
                                    eval_every=1000, checkpoint_every=10))
    path = train(cfg, tmp_path / "run").run_dir / "checkpoints" / "latest.pt"
    ckpt = load_checkpoint(path)
    refresh = load_script("refit_checkpoint").refresh_parts
    weights = []
    for seed in (3, 3, 4):
        with tempfile.TemporaryDirectory() as tmp:
            trainer = Trainer(ckpt.config, Path(tmp))
            trainer.restore(ckpt, path)
            assert trainer.optimizer.state  # the run's Adam moments
            n = refresh(trainer, ("affordance",), seed)
            assert n > 0 and not trainer.optimizer.state
            weights.append({k: v.clone() for k, v in trainer.acting.state_dict().items()})
            trainer.env.close()
    trained = ckpt.model
    for key, value in trained.items():
        same = torch.equal(weights[0][key], value)
        assert same != key.startswith("affordance."), key
        assert torch.equal(weights[0][key], weights[1][key]), key  # one seed, one draw
    assert any(not torch.equal(weights[0][k], weights[2][k]) for k in trained
               if k.startswith("affordance."))
