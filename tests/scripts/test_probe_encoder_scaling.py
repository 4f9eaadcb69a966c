"""scripts/probe_encoder_scaling.py: supervised fits of the pixel encoder on a run's buffer,
more episodes per fit, scored on the same held-out episodes."""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from script_loader import load_script

from daf.models import ModelConfig
from daf.planning import PlannerConfig
from daf.training import preset
from daf.training.config import LoopConfig
from daf.training.loop import train


def _image_run(tmp_path: Path, states: bool) -> Path:
    cfg = preset("synthetic-fast")
    cfg = replace(
        cfg, env=replace(cfg.env, kwargs={**cfg.env.kwargs, "obs": "image", "image_size": 32}),
        model=ModelConfig(encoder="resnet", latent_dim=16, hidden_dim=32, rnn_dim=32,
                          conv_channels=(8, 16), conv_strides=(2, 1), obs_decoder=states,
                          decoder_target="state"),
        optim=replace(cfg.optim, batch_size=16, updates_per_iter=2,
                      reconstruction_weight=0.5 if states else 0.0),
        planner=PlannerConfig(num_samples=16, horizon=4),
        loop=LoopConfig(seed_episodes=8, rollouts_per_iter=2, total_episodes=10,
                        explore_epsilon=0.3, eval_every=0, eval_episodes=1,
                        checkpoint_every=8))
    name = "states" if states else "frames"
    train(cfg, tmp_path / name)
    return tmp_path / name / "checkpoints" / "latest.pt"


def test_fits_grow_on_the_first_episodes_and_score_the_last(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    script = load_script("probe_encoder_scaling")
    path = _image_run(tmp_path, True)
    frames, states, episode = script.buffer_rows(path)
    assert frames.dtype == np.uint8 and frames.shape[1:] == (32, 32, 3)
    assert len(frames) == len(states) == len(episode) and states.shape[1] > 0
    ids = np.unique(episode)
    train_rows, test_rows = script.split(episode, 3, 2)
    assert set(episode[test_rows]) == set(ids[-3:])
    assert set(episode[train_rows]) == set(ids[:2])
    wider, same_test = script.split(episode, 3, 5)
    np.testing.assert_array_equal(same_test, test_rows)
    assert set(train_rows) < set(wider) and not set(wider) & set(test_rows)

    out = tmp_path / "scaling"
    monkeypatch.setattr(sys, "argv", ["probe", str(path), "--test-episodes", "3",
                                      "--train-episodes", "5", "2", "--updates", "3",
                                      "--batch", "8", "--out", str(out)])
    script.main()
    result = json.loads(out.with_suffix(".json").read_text())
    assert [f["train_episodes"] for f in result["fits"]] == [2, 5]
    assert [f["train_rows"] for f in result["fits"]] == [len(train_rows), len(wider)]
    for f in result["fits"]:
        assert f["test_rows"] == len(test_rows) and np.isfinite(f["test_loss"])
        assert f["train_mean_baseline"]["test_loss"] > 0
        assert 0 < f["train_rows_read"] <= f["train_rows"] and np.isfinite(f["train_loss"])
        assert all(name.startswith("column/") for name in f["test_loss_columns"])
    monkeypatch.setattr(sys, "argv", ["probe", str(path), "--test-episodes", "3",
                                      "--train-episodes", "50", "--out", str(tmp_path / "x")])
    with pytest.raises(SystemExit, match="holds 10 episodes"):
        script.main()
    assert not (tmp_path / "x.json").exists()


def test_refuses_runs_it_cannot_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    script = load_script("probe_encoder_scaling")
    path = _image_run(tmp_path, False)  # no states recorded beside the frames
    with pytest.raises(SystemExit, match="records no states"):
        script.buffer_rows(path)
    monkeypatch.setattr(sys, "argv", ["probe", str(tmp_path / "none.pt"), "--out", "x"])
    with pytest.raises(SystemExit, match="does not exist"):
        script.main()
