from __future__ import annotations

import json
from pathlib import Path

import pytest

import daf
from daf.configs import get_config as preset
from daf.errors import DafError
from daf.experiments.figures import (
    PAPER_LABELS,
    learning_curves,
    plot_experiment,
    reference_success,
)
from daf.experiments.sweeps import EXPERIMENTS, nearest_snapshots
from daf.models import DAFModel
from daf.training.checkpoint import PolicyFile, save_policy


def _results(tmp_path: Path) -> Path:
    folder = tmp_path / "results" / "tool-use"
    for method, rates in (("daf", (0.2, 0.6)), ("gc-planet", (0.1, 0.3))):
        log = folder / "logs" / f"{method}-seed0"
        log.mkdir(parents=True)
        rows = [f"{n},{r},{r / 2},{0.75 * r}" for n, r in zip((100, 200), rates, strict=True)]
        (log / "eval.csv").write_text("episodes,success/red,success/blue,success/mean\n"
                                      + "\n".join(rows) + "\n")
    agents = tmp_path / "results" / "agents"
    agents.mkdir()
    for agent, task, rate in (("oracle", "red", 1.0), ("plan-skeleton", "red", 0.02),
                              ("oracle", "blue", 0.97)):
        (agents / f"{agent}_{task}.json").write_text(json.dumps(
            {"episodes": 100, "success_rate": rate, "success_by_task": {task: rate}}))
    return folder


def test_every_method_of_every_experiment_has_a_legend_label() -> None:
    unlabelled = sorted(f"{e.name}: {m}" for e in EXPERIMENTS.values() for m in e.methods
                        if m not in PAPER_LABELS)
    assert unlabelled == []


def test_reference_lines_come_from_the_agent_files(tmp_path: Path) -> None:
    folder = _results(tmp_path)
    agents = folder.parent / "agents"
    assert reference_success(agents, "red") == {"oracle": (1.0, 100),
                                                "plan-skeleton": (0.02, 100)}
    assert reference_success(agents, "blue") == {"oracle": (0.97, 100)}
    assert reference_success(agents, "stack") == {}
    out = plot_experiment(folder)  # no snapshots: the learning curves only
    assert out == [folder / "learning_curves.png"] and out[0].stat().st_size > 10_000
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["gc-planet"]["red"][-1] == {"episodes": 200, "success": 0.3, "std": 0.0,
                                               "seeds": 1}
    plain = learning_curves(folder, tmp_path / "plain.png", agents=tmp_path / "none")
    assert plain.stat().st_size != out[0].stat().st_size  # the reference lines were drawn


def test_a_subset_of_methods_is_drawn_in_the_order_asked(tmp_path: Path) -> None:
    folder = _results(tmp_path)
    plot_experiment(folder)
    both = folder / "learning_curves.png"
    one = learning_curves(folder, methods=["gc-planet"])
    assert one == folder / "learning_curves_gc-planet.png"
    assert one.stat().st_size != both.stat().st_size
    assert learning_curves(folder, methods=["gc-planet", "daf"]).name == (
        "learning_curves_gc-planet+daf.png")
    with pytest.raises(DafError, match="method 'planet' has no results in .*; allowed: daf, "
                                       "gc-planet"):
        learning_curves(folder, methods=["planet"])


def test_snapshots_nearest_the_targets_are_copied_small(tmp_path: Path) -> None:
    cfg = preset("synthetic-fast")
    env = daf.make("synthetic", num_locks=3, window=0.4)
    shape = (5,)
    model = DAFModel(env.library, shape, cfg.model)
    run = tmp_path / "run"
    for n in (150, 210, 300, 400, 1000):
        save_policy(run / "checkpoints" / f"model_{n:06d}.pt",
                    PolicyFile(cfg, env.library, shape, model.state_dict(), n))
    assert list(nearest_snapshots(run, (200, 400, 1000, 1100))) == [210, 400, 1000]
    with pytest.raises(StopIteration):
        next(iter(nearest_snapshots(tmp_path / "empty", (200,))))
    env.close()
