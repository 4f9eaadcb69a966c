"""Run folders survive kills, full disks and bad input: TensorBoard and CSV logs across
resumes, snapshots, restarts, the run lock, extended budgets, divergence, bad checkpoints."""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
import torch

from daf.configs import get_config as preset
from daf.planning import PlannerConfig
from daf.training import RunConfig, load_checkpoint, resume, train
from daf.training import loop as loop_module
from daf.training.checkpoint import CheckpointError, load_policy
from daf.training.config import ConfigError, LoopConfig, config_from_dict, config_to_dict
from daf.training.evaluate import evaluate_checkpoint
from daf.training.logger import read_csv
from daf.training.loop import TrainingDiverged
from daf.training.runfolder import RunFolderError, run_lock
from daf.training.validation import validate

SRC = Path(__file__).resolve().parents[2] / "src"


def tiny(total: int = 18) -> RunConfig:
    """Seed 6 episodes, then iterations of 4 to ``total``; checkpoints every 4."""
    cfg = preset("synthetic-fast")
    return replace(
        cfg,
        optim=replace(cfg.optim, batch_size=8, updates_per_iter=2),
        planner=PlannerConfig(num_samples=16, horizon=4),
        loop=LoopConfig(seed_episodes=6, rollouts_per_iter=4, total_episodes=total,
                        explore_epsilon=0.3, eval_every=8, eval_episodes=1,
                        checkpoint_every=4),
    )


def _rows(path: Path) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in read_csv(path)]


def _scalars(run: Path) -> dict[str, list[tuple[int, float]]]:
    """Every TensorBoard scalar of ``run`` but the timings, as (step, value) per tag."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run / "tb"))
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)]
            for tag in acc.Tags()["scalars"] if not tag.endswith("wall_s")}


def _same_weights(a: Path, b: Path) -> None:
    wa, wb = load_checkpoint(a).model, load_checkpoint(b).model
    assert wa.keys() == wb.keys()
    for name, tensor in wa.items():
        assert torch.equal(tensor, wb[name]), name


KILLER = """
import json, os, signal, sys
from pathlib import Path
from daf.training import loop, runs
from daf.training.config import config_from_dict

cfg_path, run, kill_at = sys.argv[1], Path(sys.argv[2]), int(sys.argv[3])
save = loop.Trainer.save

def killing_save(self):
    if self.counters["episodes"] >= kill_at:
        os.kill(os.getpid(), signal.SIGKILL)
    return save(self)

loop.Trainer.save = killing_save
runs.train(config_from_dict(json.loads(Path(cfg_path).read_text())), run)
"""


def _killed(cfg: RunConfig, run: Path, kill_at: int, tmp_path: Path) -> None:
    """Train ``cfg`` in ``run`` in a child process SIGKILLed as it is about to write the
    checkpoint at ``kill_at`` episodes: its rows of that step are logged, its checkpoint
    is not."""
    cfg_path = tmp_path / "cfg.json"
    cfg_path.write_text(json.dumps(config_to_dict(cfg)))
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    proc = subprocess.run([sys.executable, "-c", KILLER, str(cfg_path), str(run),
                           str(kill_at)], env=env, capture_output=True, timeout=300)
    assert proc.returncode == -9, proc.stderr.decode()[-2000:]


@pytest.mark.slow  # a child process, killed
def test_killed_and_resumed_runs_keep_every_scalar_and_row_once(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = tiny()
    full, cut = tmp_path / "full", tmp_path / "cut"
    train(cfg, full)
    _killed(cfg, cut, 14, tmp_path)  # checkpoint at 10; rows at 14 logged
    assert load_checkpoint(cut / "checkpoints" / "latest.pt").counters["episodes"] == 10
    assert [r["episodes"] for r in read_csv(cut / "train.csv")] == ["10", "14"]
    save = loop_module.Trainer.save

    def interrupted(self: Any) -> Path:  # stopped as it checkpoints 18: its events flushed
        if self.counters["episodes"] >= 18:
            raise KeyboardInterrupt
        return save(self)

    monkeypatch.setattr(loop_module.Trainer, "save", interrupted)
    with pytest.raises(KeyboardInterrupt):
        resume(cut)  # checkpoint at 14; rows and events at 18 logged
    monkeypatch.undo()
    assert 18 in [s for s, _ in _scalars(cut)["train/loss"]]
    with (cut / "train.csv").open("a") as f:
        f.write("22,0.5,0.")  # a row torn by the kill
    resume(cut)
    resume(cut)  # a finished run resumed: nothing trains, nothing is lost
    expected = _scalars(full)
    assert expected["train/loss"] and [s for s, _ in expected["eval/success/mean"]] == [10, 18]
    assert _scalars(cut) == expected
    for name in ("seed.csv", "train.csv", "eval.csv"):
        assert _rows(cut / name) == _rows(full / name), name
    _same_weights(full / "checkpoints" / "latest.pt", cut / "checkpoints" / "latest.pt")
    assert not list(cut.rglob("*.tmp"))


def test_csv_rows_after_the_checkpoint_and_a_torn_line_are_dropped(tmp_path: Path) -> None:
    cfg = tiny()
    full, cut = tmp_path / "full", tmp_path / "cut"
    train(cfg, full)
    train(cfg, cut, stop_after=10)
    with (cut / "train.csv").open("a") as f:
        f.write("14,9,9,9,9,9,9,9,9\n1")  # a later row, then one torn to its first digit
    with (cut / "eval.csv").open("a") as f:
        f.write("14,1.0\n1")
    resume(cut, stop_after=10)  # resumed where it is: the logs are cut to the checkpoint
    assert [r["episodes"] for r in read_csv(cut / "train.csv")] == ["10"]
    assert [r["episodes"] for r in read_csv(cut / "eval.csv")] == ["10"]
    resume(cut)
    for name in ("train.csv", "eval.csv"):
        assert _rows(cut / name) == _rows(full / name), name


def test_no_kill_loses_a_model_snapshot(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = tiny(14)
    full, cut = tmp_path / "full", tmp_path / "cut"
    train(cfg, full)
    snaps = sorted(p.name for p in (full / "checkpoints").glob("model_*.pt"))
    assert snaps == ["model_000010.pt", "model_000014.pt"]

    save_policy = loop_module.save_policy

    def dying(path: Path, policy: Any) -> None:  # killed while writing the snapshot at 14
        if policy.episodes == 14:
            raise KeyboardInterrupt
        save_policy(path, policy)

    monkeypatch.setattr(loop_module, "save_policy", dying)
    with pytest.raises(KeyboardInterrupt):
        train(cfg, cut)
    monkeypatch.undo()
    assert load_checkpoint(cut / "checkpoints" / "latest.pt").counters["episodes"] == 10
    (cut / "checkpoints" / "model_000010.pt").unlink()  # lost some other way: rebuilt
    resume(cut)
    assert sorted(p.name for p in (cut / "checkpoints").glob("model_*.pt")) == snaps
    for name in snaps:
        a = load_policy(full / "checkpoints" / name).model
        b = load_policy(cut / "checkpoints" / name).model
        assert all(torch.equal(a[k], b[k]) for k in a), name


def test_a_run_killed_before_its_first_checkpoint_restarts(tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    cfg = tiny(14)
    full, cut = tmp_path / "full", tmp_path / "cut"
    train(cfg, full)

    def killed(self: Any) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(loop_module.Trainer, "save", killed)
    with pytest.raises(KeyboardInterrupt):
        train(cfg, cut)
    monkeypatch.undo()
    assert (cut / "config.json").is_file() and (cut / "train.csv").is_file()
    assert not (cut / "checkpoints" / "latest.pt").exists()
    resume(cut)
    for name in ("seed.csv", "train.csv", "eval.csv"):
        assert _rows(cut / name) == _rows(full / name), name
    assert _scalars(cut) == _scalars(full)
    _same_weights(full / "checkpoints" / "latest.pt", cut / "checkpoints" / "latest.pt")


def test_train_refuses_a_folder_with_another_runs_leftovers(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "train.csv").write_text("episodes,loss\n10,1.0\n")
    with pytest.raises(ConfigError, match=r"holds files of another run \(train.csv\) but no "
                                          r"config.json"):
        train(tiny(), logs)
    assert (logs / "train.csv").read_text() == "episodes,loss\n10,1.0\n"
    other = tmp_path / "other"
    other.mkdir()
    (other / "config.json").write_text(json.dumps(config_to_dict(tiny(30)), indent=2) + "\n")
    with pytest.raises(ConfigError, match="already holds a run of another config"):
        train(tiny(), other)
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "notes.txt").write_text("mine")
    assert train(tiny(10), empty).episodes == 10  # an empty folder, or one of other files


def test_a_run_folder_is_locked_by_the_process_training_in_it(tmp_path: Path) -> None:
    run = tmp_path / "run"
    train(tiny(10), run)
    with run_lock(run):  # held as another process would hold it (flock: per open file)
        for attempt in (lambda: resume(run), lambda: train(tiny(10), run)):
            with pytest.raises(RunFolderError, match=rf"in use by another daf train "
                                                     rf"\(pid {os.getpid()}\)"):
                attempt()
    assert resume(run).episodes == 10  # released


def test_resume_checks_config_json_against_the_checkpoint(tmp_path: Path) -> None:
    run = tmp_path / "run"
    train(tiny(10), run)
    config = run / "config.json"
    good = config.read_text()
    config.write_text("{not json")
    with pytest.raises(CheckpointError, match="config.json is not a daf run config"):
        resume(run)
    config.write_text('{"optim": {"learning_rate": 1}}')
    with pytest.raises(CheckpointError, match="is not a daf run config .*unknown optim"):
        resume(run)
    config.write_text(json.dumps(config_to_dict(replace(tiny(10), seed=3)), indent=2))
    with pytest.raises(CheckpointError, match=r"does not hold the config of the run's "
                                              r"checkpoint .*\(they differ in seed\)"):
        resume(run)
    config.write_text(good)
    assert resume(run).episodes == 10


def test_an_extended_run_equals_one_started_with_the_larger_budget(tmp_path: Path) -> None:
    long, short = tmp_path / "long", tmp_path / "short"
    train(tiny(18), long)
    train(tiny(10), short)
    assert resume(short, total_episodes=18).episodes == 18
    assert _rows(short / "train.csv") == _rows(long / "train.csv")
    _same_weights(long / "checkpoints" / "latest.pt", short / "checkpoints" / "latest.pt")
    assert config_from_dict(json.loads((short / "config.json").read_text())) == tiny(18)
    assert load_checkpoint(short / "checkpoints" / "latest.pt").config == tiny(18)
    with pytest.raises(ConfigError, match="can only extend a resumed run: give at least its "
                                          "budget 18, got 14"):
        resume(short, total_episodes=14)


def test_a_run_whose_last_iteration_was_cut_short_is_not_extended(tmp_path: Path) -> None:
    run = tmp_path / "run"
    train(tiny(12), run)  # 6 seed episodes, then 4, then 2
    with pytest.raises(ConfigError, match="cannot be extended: its last iteration was cut "
                                          "short at 12 episodes"):
        resume(run, total_episodes=18)


@pytest.mark.parametrize(("section", "name", "value", "message"), [
    ("optim", "lr", float("inf"), "optim.lr must be a finite number, got inf"),
    ("optim", "lr", float("nan"), "optim.lr must be a finite number, got nan"),
    ("optim", "lr", 5.0, r"optim.lr must be in \(0, 1\], got 5.0"),
    ("optim", "grad_clip", float("inf"), "optim.grad_clip must be a finite number"),
    ("loop", "explore_epsilon", float("nan"), "loop.explore_epsilon must be a finite number"),
    ("planner", "uniform_mix", float("inf"), "planner.uniform_mix must be a finite number"),
    ("loop", "seed_episodes", 18, r"loop.seed_episodes \(18\) must be below "
                                  r"loop.total_episodes \(18\)"),
    ("loop", "seed_episodes", 30, r"loop.seed_episodes \(30\) must be below"),
])
def test_validation_refuses_non_finite_numbers_and_empty_budgets(
        section: str, name: str, value: float, message: str, tmp_path: Path) -> None:
    cfg = tiny()
    cfg = replace(cfg, **{section: replace(getattr(cfg, section), **{name: value})})
    with pytest.raises(ConfigError, match=message):
        validate(cfg)
    with pytest.raises(ConfigError, match=message):
        train(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists()  # refused before any work


def test_a_non_finite_loss_stops_the_run_and_keeps_the_last_checkpoint(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    run = tmp_path / "run"
    loss = loop_module.Trainer._loss

    def poisoned(self: Any, model: Any, batch: Any) -> Any:
        total, parts = loss(self, model, batch)
        return (total * float("nan"), parts) if self.counters["episodes"] >= 14 else (
            total, parts)

    monkeypatch.setattr(loop_module.Trainer, "_loss", poisoned)
    latest = run / "checkpoints" / "latest.pt"
    with pytest.raises(TrainingDiverged, match=r"training stopped: the loss became nan at "
                                               r"update 5 \(episode 14\); the last "
                                               r"checkpoint, .*latest.pt at episode 14, is kept"):
        train(tiny(), run)
    assert load_checkpoint(latest).counters["episodes"] == 14
    before = latest.read_bytes()
    with pytest.raises(TrainingDiverged):
        resume(run)
    assert latest.read_bytes() == before


def test_a_non_finite_weight_stops_the_run(tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    step = loop_module.Trainer._update_step

    calls = [0]

    def poisoned(self: Any, sums: Any) -> None:
        step(self, sums)
        calls[0] += 1
        if calls[0] == 4:  # the last update of the iteration that starts at 10 episodes
            with torch.no_grad():
                next(self.model.parameters()).fill_(float("inf"))

    monkeypatch.setattr(loop_module.Trainer, "_update_step", poisoned)
    name = next(iter(dict(loop_module.Trainer(tiny(), tmp_path / "x").model.named_parameters())))
    with pytest.raises(TrainingDiverged, match=rf"training stopped: weight {name} became "
                                               r"non-finite at update 4 \(episode 10\); the "
                                               r"last checkpoint, .* at episode 10, is kept"):
        train(tiny(), tmp_path / "run")


class Thing:
    """Not a tensor: what torch refuses to read under ``weights_only=True``."""


def test_bad_checkpoint_files_are_reported_in_one_line(tmp_path: Path) -> None:
    run = tmp_path / "run"
    train(tiny(10), run)
    latest = run / "checkpoints" / "latest.pt"
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    with pytest.raises(CheckpointError, match="not a daf checkpoint"):
        evaluate_checkpoint(foreign, episodes=1, seed=0)
    torch.save({"format_version": 1, "kind": "daf-policy"}, foreign)
    with pytest.raises(CheckpointError, match="bad or missing field"):
        evaluate_checkpoint(foreign, episodes=1, seed=0)

    torch.save({"format_version": 1, "thing": Thing()}, foreign)
    with pytest.raises(CheckpointError, match="corrupt checkpoint") as info:
        evaluate_checkpoint(foreign, episodes=1, seed=0)
    assert "weights_only" not in str(info.value) and "\n" not in str(info.value)
    raw = torch.load(latest, weights_only=True)
    name = next(iter(raw["model"]))
    raw["model"][name] = torch.zeros(2, 3, 5)
    torch.save(raw, latest)
    for attempt in (lambda: resume(run),
                    lambda: evaluate_checkpoint(latest, episodes=1, seed=0)):
        with pytest.raises(CheckpointError, match=rf"does not fit the model its config "
                                                  rf"builds: weight '{name}' has shape "
                                                  r"\[2, 3, 5\] in the file"):
            attempt()
    del raw["model"][name]
    torch.save(raw, latest)
    with pytest.raises(CheckpointError, match=f"it lacks weight '{name}'"):
        resume(run)


def test_a_full_disk_ends_the_run_in_one_line_and_leaves_no_partial_file(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    run = tmp_path / "run"
    train(tiny(14), run, stop_after=10)
    latest = run / "checkpoints" / "latest.pt"
    before = latest.read_bytes()
    rows = (run / "train.csv").read_text()
    save = torch.save

    def full_disk(obj: Any, f: Any, *args: Any, **kwargs: Any) -> None:
        f.write(b"partial")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(torch, "save", full_disk)
    with pytest.raises(RunFolderError, match=r"cannot write .*model_000014.pt: No space left "
                                             r"on device \(ENOSPC\); free some space"):
        resume(run)
    monkeypatch.setattr(torch, "save", save)
    assert latest.read_bytes() == before
    assert not list(run.rglob("*.tmp"))
    assert (run / "train.csv").read_text().startswith(rows)

    from daf.training import runfolder

    def read_only(*args: Any, **kwargs: Any) -> Any:
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(runfolder, "open", read_only, raising=False)
    with pytest.raises(RunFolderError, match=r"cannot write .*config.json: Read-only file "
                                             r"system \(EROFS\); the run folder must be"):
        train(tiny(10), tmp_path / "new")
    monkeypatch.undo()
    assert not list((tmp_path / "new").rglob("*.tmp"))
    assert resume(run).episodes == 14


def test_daf_train_resume_takes_a_larger_budget_and_refuses_other_overrides(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from daf.cli import main

    run = tmp_path / "run"
    train(tiny(10), run)
    capsys.readouterr()
    for args, message in (
            (["--config.optim.lr", "0.01"], "--config.optim.lr cannot change a resumed run"),
            (["--config.loop.eval-every", "4"], "--config.loop.eval-every cannot change"),
            (["--out", str(tmp_path / "x")], "--out does not apply to --resume")):
        assert main(["train", "--resume", str(run), *args]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"daf train: error: {message}") and err.count("\n") == 1, err
    assert main(["train", "--resume", str(run), "--config.loop.total-episodes", "14"]) == 0
    assert load_checkpoint(run / "checkpoints" / "latest.pt").counters["episodes"] == 14
    capsys.readouterr()
    assert main(["train", "synthetic-fast", "--config.optim.lr", "inf",
                 "--out", str(tmp_path / "inf")]) == 2
    assert capsys.readouterr().err == ("daf train: error: optim.lr must be a finite number, "
                                       "got inf\n")
    assert not (tmp_path / "inf").exists()


def test_a_buffer_too_small_for_an_episode_is_one_line(tmp_path: Path) -> None:
    cfg = tiny()
    cfg = replace(cfg, loop=replace(cfg.loop, buffer_capacity=3))
    with pytest.raises(ConfigError, match=r"loop.buffer_capacity \(3 rows\) is smaller than "
                                          "one episode"):
        train(cfg, tmp_path / "run")
