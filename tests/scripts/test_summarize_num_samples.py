"""scripts/summarize_num_samples.py: the per-group means of the planner-breadth ablation."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from script_loader import load_script


def _write(folder: Path, model: str, task: str, seed: int, n: int, success: float) -> None:
    record = {"checkpoint": "x.pt", "success": {task: success}, "seed": seed,
              "planner_overrides": {"num_samples": n}}
    (folder / f"{model}_{task}_{seed}_n{n}.json").write_text(json.dumps(record))


def test_group_means_average_each_model_over_the_seed_sets_first(tmp_path: Path) -> None:
    summarize = load_script("summarize_num_samples")
    _write(tmp_path, "ensemble-seed0", "blue", 1, 1000, 0.5)
    _write(tmp_path, "ensemble-seed0", "blue", 2, 1000, 1.0)
    _write(tmp_path, "ensemble-seed3", "blue", 1, 1000, 0.25)
    _write(tmp_path, "ensemble-seed3", "blue", 2, 1000, 0.25)
    _write(tmp_path, "ensemble-seed3", "blue", 1, 3000, 0.75)  # one set only: left out
    _write(tmp_path, "preset-seed0", "blue", 1, 3000, 0.9)
    _write(tmp_path, "preset-seed0", "blue", 2, 3000, 0.7)
    (tmp_path / "notes.json").write_text("{}")  # not a measurement: ignored
    rows = {(g, t, n): per_model
            for g, t, n, per_model in summarize.group_means(summarize.read_cells(tmp_path))}
    assert rows[("ensemble", "blue", 1000)] == {"ensemble-seed0": pytest.approx(0.75),
                                                "ensemble-seed3": pytest.approx(0.25)}
    assert ("ensemble", "blue", 3000) not in rows
    assert rows[("preset", "blue", 3000)] == {"preset-seed0": pytest.approx(0.8)}
    summary = summarize.summary(summarize.read_cells(tmp_path))
    assert summary["ensemble-n1000"]["blue"][0]["success"] == pytest.approx(0.5)


def test_summary_is_in_the_experiments_format(tmp_path: Path) -> None:
    summarize = load_script("summarize_num_samples")
    for seed, success in ((1, 0.5), (2, 1.0)):
        _write(tmp_path, "preset-seed0", "red", seed, 3000, success)
        _write(tmp_path, "preset-seed1", "red", seed, 3000, 0.25)
    out = summarize.summary(summarize.read_cells(tmp_path))
    assert list(out) == ["preset-n3000"]
    (entry,) = out["preset-n3000"]["red"]
    assert entry == {"episodes": 1000, "success": pytest.approx(0.5),
                     "std": pytest.approx(0.25), "seeds": 2}
