from __future__ import annotations

import json
from pathlib import Path

import pytest

from daf.cli import main
from daf.experiments import sweeps
from daf.training.validation import validate


def test_sweep_runs_resumes_and_summarises(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    exp = sweeps.Experiment("tiny", {"daf": "synthetic-fast"}, seeds=(0, 1), episodes=110)
    monkeypatch.setitem(sweeps.EXPERIMENTS, "tiny", exp)
    runs, results = tmp_path / "runs", tmp_path / "results"
    args = ["experiment", "tiny", "--workers", "2", "--runs", str(runs),
            "--results", str(results)]
    assert main(args) == 0
    summary = json.loads((results / "tiny" / "summary.json").read_text())
    points = summary["daf"]["chain"]
    assert points[-1]["episodes"] == 110 and points[-1]["seeds"] == 2
    assert all(0.0 <= p["success"] <= 1.0 and p["std"] >= 0.0 for p in points)
    assert (results / "tiny" / "learning_curves.png").stat().st_size > 5000
    assert (results / "tiny" / "logs" / "daf-seed1" / "eval.csv").is_file()
    # the wall clock of a run is its logged iteration time, whichever invocation ran it
    wall = json.loads((results / "tiny" / "wall_clock.json").read_text())
    iteration = sweeps.iteration_seconds(runs / "tiny" / "daf-seed0" / "train.csv")
    assert iteration > 0 and wall["daf-seed0"] == pytest.approx(iteration, abs=0.06)
    # started again: finished runs are resumed at their budget, nothing retrained
    before = (runs / "tiny" / "daf-seed0" / "eval.csv").read_text()
    assert main(args) == 0
    assert (runs / "tiny" / "daf-seed0" / "eval.csv").read_text() == before
    assert json.loads((results / "tiny" / "wall_clock.json").read_text()) == wall
    # the figure regenerates from the logs alone
    (results / "tiny" / "learning_curves.png").unlink()
    assert main(["plot", "tiny", "--results", str(results)]) == 0
    assert (results / "tiny" / "learning_curves.png").is_file()


def test_unknown_experiment_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiment", "fig9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown experiment 'fig9'; allowed:" in err[0]


def test_fine_tuned_method_starts_from_its_source_run(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    exp = sweeps.Experiment("ft", {"src": "synthetic-fast", "ft": "synthetic-fast"},
                            seeds=(0,), episodes=110, budgets={"ft": 105},
                            sources={"ft": "src"},
                            overrides={"ft": {"optim.updates_per_iter": 7}})
    monkeypatch.setitem(sweeps.EXPERIMENTS, "ft", exp)
    runs, results = tmp_path / "runs", tmp_path / "results"
    base = ["experiment", "ft", "--runs", str(runs), "--results", str(results)]
    # the fine-tuned run alone, before its source exists: one-line error, nothing written
    assert main([*base, "--methods", "ft"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "need their source runs: ft (needs src)" in err[0]
    assert not (runs / "ft" / "ft-seed0").exists()
    assert main([*base, "--workers", "2"]) == 0
    cfg = json.loads((runs / "ft" / "ft-seed0" / "config.json").read_text())
    assert cfg["init_from"] == str(runs / "ft" / "src-seed0")
    assert cfg["optim"]["updates_per_iter"] == 7  # the ablation's override
    summary = json.loads((results / "ft" / "summary.json").read_text())
    assert summary["src"]["chain"][-1]["episodes"] == 110
    assert summary["ft"]["chain"][-1]["episodes"] == 105


def test_every_experiment_names_known_configurations_and_sources() -> None:
    from daf.configs import CONFIGS

    for exp in sweeps.EXPERIMENTS.values():
        assert set(exp.methods.values()) <= set(CONFIGS), exp.name
        assert set(exp.overrides) <= set(exp.methods), exp.name
        for method in exp.methods:
            validate(exp.config(method))
        assert set(exp.sources) <= set(exp.methods), exp.name
        assert set(exp.sources.values()) <= set(exp.methods), exp.name
        assert set(exp.budgets) <= set(exp.methods), exp.name
    transfer = sweeps.EXPERIMENTS["kitchen-transfer"]
    for method, source in transfer.sources.items():  # weights can carry over
        ft, src = transfer.config(method), transfer.config(source)
        assert ft.model == src.model and ft.env.domain == src.env.domain, method
    assert transfer.budget("kitchen-coffee-finetune") == 300
    ablation = sweeps.EXPERIMENTS["tool-use-ablations"].config("no-probes")
    assert ablation.loop.affordance_probes == 0
    assert ablation.loop.eval_num_samples == 3000


def test_threads_apply_to_started_and_resumed_runs(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    import dataclasses

    import torch

    from daf.configs import get_config as preset
    from daf.training import train
    from daf.training.checkpoint import load_checkpoint

    before = torch.get_num_threads()
    cfg = preset("synthetic-fast")
    cfg = dataclasses.replace(cfg, loop=dataclasses.replace(
        cfg.loop, seed_episodes=20, total_episodes=40, eval_episodes=2, eval_every=0))
    folder = tmp_path / "run"
    try:
        train(cfg, folder, stop_after=30, threads=2)  # interrupted at 30 on two threads
        assert torch.get_num_threads() == 2
        first = (folder / "train.csv").read_text()
        # the sweep resumes it on one thread: it goes on from 30, its config untouched
        sweeps._train_one(preset("synthetic-fast"), 0, 40, str(folder), threads=1)
        assert torch.get_num_threads() == 1
        assert (folder / "train.csv").read_text().startswith(first)
        ckpt = load_checkpoint(folder / "checkpoints" / "latest.pt")
        assert ckpt.counters["episodes"] == 40 and ckpt.config.loop.torch_threads == 1
    finally:
        torch.set_num_threads(before)
    assert main(["experiment", "synthetic", "--threads", "0", "--runs", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--threads must be at least 1, got 0" in err[0]


_REAL_TRAIN_ONE = sweeps._train_one


def _dies_once(cfg: object, seed: int, episodes: int, run_dir: str,
               init_from: str | None = None, threads: int | None = None) -> dict[str, object]:
    """A sweep worker whose process dies (as if killed) at its first call for a run."""
    import os

    marker = Path(run_dir).parent / f".died-{Path(run_dir).name}"
    if not marker.exists():
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.write_text("died")
        os._exit(9)
    return _REAL_TRAIN_ONE(cfg, seed, episodes, run_dir, init_from, threads)  # type: ignore[arg-type]


def test_a_dead_worker_is_resumed_and_a_failing_run_is_reported_in_one_line(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    exp = sweeps.Experiment("flaky", {"ok": "synthetic-fast", "bad": "synthetic-fast"},
                            seeds=(0,), episodes=110,
                            overrides={"bad": {"optim.lr": -1.0}})
    monkeypatch.setitem(sweeps.EXPERIMENTS, "flaky", exp)
    monkeypatch.setattr(sweeps, "_train_one", _dies_once)
    runs, results = tmp_path / "runs", tmp_path / "results"
    args = ["experiment", "flaky", "--workers", "1", "--runs", str(runs),
            "--results", str(results)]
    assert main(args) == 2
    captured = capsys.readouterr()
    assert "ok-seed0: its worker process died; resuming it" in captured.out
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and "1 run(s) of flaky failed: bad-seed0 (" in err[0]
    assert "optim.lr must be > 0" in err[0]
    summary = json.loads((results / "flaky" / "summary.json").read_text())
    assert summary["ok"]["chain"][-1]["episodes"] == 110  # the other run finished
