from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import torch

import daf
from daf.configs import get_config as preset
from daf.errors import DafError
from daf.experiments.figures import (
    PAPER_LABELS,
    find_runs,
    learning_curves,
    moving_mean,
    plot_experiment,
    read_train,
    reference_success,
    run_curves,
)
from daf.experiments.sweeps import EXPERIMENTS, nearest_snapshots
from daf.models import DAFModel
from daf.training.checkpoint import PolicyFile, save_policy

RESULTS = Path(__file__).resolve().parents[2] / "results"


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


def _no_snapshot_read(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError(f"a snapshot was read: {args[:1]}")

    monkeypatch.setattr(torch, "load", refuse)


def _pixels(path: Path) -> np.ndarray:
    import matplotlib.image

    return np.asarray(matplotlib.image.imread(path))


@pytest.mark.parametrize("name", ["tool-use", "stack"])
def test_committed_figures_redraw_from_logs_and_caches_alone(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No snapshot in the folder and torch.load refused: the learning curves, heatmaps and
    calibration diagram are redrawn, pixel for pixel the committed ones."""
    folder = tmp_path / name
    shutil.copytree(RESULTS / name, folder, ignore=shutil.ignore_patterns("*.pt", "snapshots"))
    shutil.copytree(RESULTS / "agents", tmp_path / "agents")
    for png in ("learning_curves.png", "plan_scores.png", "calibration.png"):
        (folder / png).unlink()
    _no_snapshot_read(monkeypatch)
    out = plot_experiment(folder)
    assert [p.name for p in out] == ["learning_curves.png", "plan_scores.png",
                                     "plan_scores.npz", "calibration.png", "calibration.json"]
    for png in ("learning_curves.png", "plan_scores.png", "calibration.png"):
        assert np.array_equal(_pixels(folder / png), _pixels(RESULTS / name / png)), png
    assert (folder / "calibration.json").read_bytes() == (
        RESULTS / name / "calibration.json").read_bytes()


def test_caches_are_recomputed_only_from_named_runs(
        tiny_snapshot: Callable[[Path, str, int], Path],
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import daf.experiments.calibration as C

    folder = _results(tmp_path)
    runs = tmp_path / "runs" / "tool-use"
    for n in (150, 210, 400, 1000):
        tiny_snapshot(runs / "daf-seed0" / "checkpoints" / f"model_{n:06d}.pt",
                           "tool-use-paper", n)
    tiny_snapshot(runs / "daf-seed1" / "checkpoints" / "model_000210.pt",
                       "tool-use-paper", 210)
    (runs / "gc-planet-seed0" / "checkpoints").mkdir(parents=True)  # not started yet
    replayed: list[Path] = []

    def pairs(path: Path, cfg: object) -> tuple[np.ndarray, np.ndarray]:
        replayed.append(path)
        return np.array([0.1, 0.9, 0.8]), np.array([0.0, 1.0, 0.0])

    monkeypatch.setattr(C, "collect_pairs", pairs)
    assert find_runs([runs]) == {"daf": runs / "daf-seed0", "gc-planet": runs / "gc-planet-seed0"}
    with pytest.raises(DafError, match="no checkpoints/model_"):
        plot_experiment(folder, runs=[runs])
    shutil.rmtree(runs / "gc-planet-seed0")
    out = plot_experiment(folder, runs=[runs])
    assert [p.name for p in out] == ["learning_curves.png", "plan_scores.png",
                                     "plan_scores.npz", "calibration.png", "calibration.json"]
    assert replayed == [runs / "daf-seed0" / "checkpoints" / "model_001000.pt"]
    with np.load(folder / "plan_scores.npz") as data:
        meta = json.loads(str(data["meta"]))
    # the experiment's snapshot episodes (200, 400, 1000) of the seed-0 run, both tasks
    assert [p[2] for p in meta["panels"]] == [210, 210, 400, 400, 1000, 1000]
    assert json.loads((folder / "calibration.json").read_text())["episodes"] == 1000
    drawn = {p: (folder / p).read_bytes() for p in ("plan_scores.png", "calibration.png")}
    # the runs gone: redrawn from the caches, the same pictures, no snapshot read
    shutil.rmtree(tmp_path / "runs")
    _no_snapshot_read(monkeypatch)
    for p in drawn:
        (folder / p).unlink()
    plot_experiment(folder)
    assert {p: (folder / p).read_bytes() for p in drawn} == drawn
    with pytest.raises(DafError, match="no such folder"):
        plot_experiment(folder, runs=[tmp_path / "runs"])


def test_runs_are_found_by_name_and_a_wrong_one_is_named(tmp_path: Path) -> None:
    for run in ("daf-seed0", "daf-seed1", "daf-no-rnn-seed0", "gc-planet-seed1"):
        (tmp_path / "exp" / run / "checkpoints").mkdir(parents=True)
    exp = tmp_path / "exp"
    assert find_runs([exp]) == {"daf": exp / "daf-seed0"}  # seed 0 of a sweep folder
    assert find_runs([exp / "gc-planet-seed1", exp / "daf-seed1"]) == {
        "gc-planet": exp / "gc-planet-seed1", "daf": exp / "daf-seed1"}
    with pytest.raises(DafError, match="two DAF runs"):
        find_runs([exp, exp / "daf-seed1"])
    with pytest.raises(DafError, match="daf-no-rnn-seed0: not a DAF or GC-PlaNet run; allowed"):
        find_runs([exp / "daf-no-rnn-seed0"])
    with pytest.raises(DafError, match="no DAF or GC-PlaNet run; allowed"):
        find_runs([exp / "daf-seed0" / "checkpoints"])


def _run(tmp_path: Path) -> Path:
    run = tmp_path / "my-run"
    run.mkdir()
    rows = ["episodes,loss,train_success,train_success/red,train_success/blue"]
    for i in range(1, 21):
        red = "nan" if i == 3 else ("1.0" if i > 10 else "0.0")
        rows.append(f"{10 * i},0.5,0.5,{red},{'' if i == 4 else 0.25}")
    (run / "train.csv").write_text("\n".join(rows) + "\n")
    (run / "eval.csv").write_text("episodes,success/red,success/blue,success/mean\n"
                                  "100,0.2,0.1,0.15\n200,0.9,0.3,0.6\n")
    return run


def test_a_run_folder_is_drawn_with_a_moving_mean(tmp_path: Path) -> None:
    run = _run(tmp_path)
    train = read_train(run / "train.csv")
    assert sorted(train) == ["", "blue", "red"]
    assert len(train["red"]) == len(train["blue"]) == 19 and len(train[""]) == 20
    assert (30, 0.0) not in train["red"] and train["red"][-1] == (200, 1.0)
    assert moving_mean([(10, 0.0), (20, 1.0), (30, 1.0), (50, 0.0)], 20) == [0.0, 0.5, 1.0, 0.0]
    means = moving_mean(train["red"], 100)
    assert means[8] == 0.0 and means[-1] == 1.0 and 0.0 < means[12] < 1.0
    out = run_curves(run)
    assert out == run / "learning_curves.png" and out.stat().st_size > 20_000
    wide = run_curves(run, tmp_path / "wide.png", window=200)
    assert _pixels(wide).shape == _pixels(out).shape
    assert not np.array_equal(_pixels(wide), _pixels(out))  # the mean was drawn
    with pytest.raises(DafError, match="not a run folder"):
        run_curves(tmp_path)
