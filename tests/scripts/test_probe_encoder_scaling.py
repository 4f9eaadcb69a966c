"""scripts/probe_encoder_scaling.py: supervised fits of the pixel encoder on a run's buffer,
more episodes per fit, scored on the same held-out episodes."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from script_loader import load_script
from tiny_runs import train_tiny_image_run


def _image_run(tmp_path: Path, states: bool) -> Path:
    return train_tiny_image_run(tmp_path / ("states" if states else "frames"), states,
                                updates=2, seed_episodes=8, rollouts=2, num_samples=16)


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
