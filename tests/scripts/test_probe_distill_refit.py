"""scripts/probe_distill_refit.py: a restored run refitted with and without the encoder
distillation term, and the encoder's reading of the state beside the rollout's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from script_loader import load_script
from tiny_runs import train_tiny_image_run


def test_refits_from_the_same_run_and_reads_out_both_latents(tmp_path: Path) -> None:
    script = load_script("probe_distill_refit")
    path = train_tiny_image_run(tmp_path / "run", True, updates=4, seed_episodes=10,
                                rollouts=4, num_samples=32)
    plain, _, _ = script.refit(path, 0.0, 6)
    distilled, whole, seconds = script.refit(path, 1.0, 6)
    assert whole is distilled.buffer
    assert seconds > 0
    assert plain.cfg.optim.distill_weight == 0 and distilled.cfg.optim.distill_weight == 1
    assert plain.counters["updates"] == distilled.counters["updates"] == 4 + 6
    assert not all(torch.equal(a, b) for a, b in zip(plain.model.state_dict().values(),
                                                     distilled.model.state_dict().values(),
                                                     strict=True))
    rows = script.readout(distilled.model, whole, 32, 6, seed=0, batch=16)
    assert [r["h"] for r in rows] == [1, 2, 3, 4, 5, 6] and rows[0]["steps"] == 32
    # step 1 is the encoder's own reading: both columns agree there, not after
    assert abs(rows[0]["loss"] - rows[0]["enc_loss"]) < 1e-4 * max(rows[0]["loss"], 1.0)
    assert any(abs(r["loss"] - r["enc_loss"]) > 1e-4 for r in rows[1:] if r["steps"])

    # held out: the last 3 episodes leave the refit's buffer and are what is read out
    kept_trainer, held, _ = script.refit(path, 1.0, 6, held_out=3)
    episodes = np.unique(whole.episode)
    assert set(np.unique(held.episode)) == set(episodes[-3:])
    assert set(np.unique(kept_trainer.buffer.episode)) == set(episodes[:-3])
    assert len(held) + len(kept_trainer.buffer) == len(whole)
    np.testing.assert_array_equal(held.obs, whole.obs[len(kept_trainer.buffer):])
    np.testing.assert_array_equal(kept_trainer.buffer.obs, whole.obs[:len(kept_trainer.buffer)])
    assert script.readout(kept_trainer.model, held, 16, 6, seed=0, batch=16)[0]["steps"] == 16
    # from a snapshot's weights, with random shifts: the image run's augmentation is on
    snapshot = tmp_path / "run" / "checkpoints" / "model_000014.pt"
    assert snapshot.is_file()
    shifted, _, _ = script.refit(path, 1.0, 6, held_out=3, shift=2, weights_from=snapshot)
    assert shifted.cfg.optim.augment_shift == 2
    assert not all(torch.equal(a, b) for a, b in zip(shifted.model.state_dict().values(),
                                                     kept_trainer.model.state_dict().values(),
                                                     strict=True))
