from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from daf.cli import main

DEMO = str(Path(__file__).parents[1] / "src" / "daf" / "assets" / "tool_use_demo.pt")

RESULTS = str(Path(__file__).resolve().parents[1] / "results")


def test_rollout_prints_one_json_object(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["rollout", "--env", "tool-use", "--task", "red", "--agent", "oracle",
                 "--episodes", "2", "--seed", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["episodes"] == 2 and out["success_rate"] == 1.0
    for key in ("mean_steps", "feasible_fraction", "success_by_task"):
        assert key in out


def test_rollout_writes_a_video(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    video = tmp_path / "ep.gif"
    assert main(["rollout", "--task", "red", "--episodes", "1", "--video", str(video),
                 "--json"]) == 0
    assert video.stat().st_size > 10_000
    import imageio.v2 as imageio

    assert len(imageio.mimread(video)) > 10


@pytest.mark.parametrize(
    "args, message",
    [
        (["rollout", "--task", "purple"], "unknown task 'purple'; allowed: red, blue, stack"),
        (["rollout", "--env", "kitchenette"], "unknown env 'kitchenette'"),
        (["rollout", "--episodes", "0"], "--episodes must be at least 1"),
        (["rollout", "--video", "/tmp/x.avi", "--task", "red"], "must end in .mp4 or .gif"),
        (["fly"], "unknown command 'fly'"),
        (["rollout", "--seed", "-1", "--task", "red"], "--seed must be an int in [0, 2^32"),
        (["demo", "--seed", "-3"], "--seed must be an int in [0, 2^32"),
        (["eval", "--checkpoint", DEMO, "--seed", "-1"],
         "--seed and --episodes must keep the episodes within the validation seeds"),
        (["plot", "no-such-experiment", "--results", "/nonexistent", "--recompute"],
         "no logs at /nonexistent/no-such-experiment/logs"),
        (["plot", "/nonexistent/folder"], "/nonexistent/folder is no run folder (no eval.csv "
         "or train.csv); allowed: an experiment with results/<name>/logs"),
        (["plot", "tool-use", "--recompute", "--results", RESULTS], "--recompute needs --runs DIR"),
        (["plot", "tool-use", "--runs", "runs", "--results", RESULTS],
         "--runs is read only with --recompute"),
        (["plot", "tool-use", "--recompute", "--runs", "/nonexistent/runs", "--results", RESULTS],
         "--runs /nonexistent/runs: no such folder; allowed: run folders daf-seed<k>"),
        (["plot", "tool-use", "--out", "/tmp/x.png", "--results", RESULTS],
         "--out applies to a run folder"),
    ],
)
def test_user_errors_are_one_line(args: list[str], message: str,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_plot_of_a_run_folder_draws_its_learning_curves(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / "train.csv").write_text("episodes,train_success,train_success/red\n"
                                   "10,0.0,0.0\n20,1.0,1.0\n30,0.5,\n")
    (run / "eval.csv").write_text("episodes,success/red,success/mean\n20,0.5,0.5\n")
    assert main(["plot", str(run)]) == 0
    assert capsys.readouterr().out.strip() == str(run / "learning_curves.png")
    assert (run / "learning_curves.png").stat().st_size > 10_000
    assert main(["plot", str(run), "--out", str(tmp_path / "c.png"), "--window", "20"]) == 0
    assert (tmp_path / "c.png").is_file()
    assert main(["plot", str(run), "--recompute", "--runs", str(tmp_path)]) == 2
    assert main(["plot", str(run), "--window", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "apply to an experiment, not to the run folder" in err[0]
    assert "--window must be at least 1" in err[1]


def test_plot_draws_a_subset_of_methods(tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "exp" / "logs" / "daf-seed0"
    log.mkdir(parents=True)
    (log / "eval.csv").write_text("episodes,success/red,success/mean\n100,0.5,0.5\n")
    assert main(["plot", "exp", "--results", str(tmp_path), "--methods", "daf"]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "exp" / "learning_curves_daf.png")
    assert not (tmp_path / "exp" / "learning_curves.png").exists()
    assert main(["plot", "exp", "--results", str(tmp_path), "--methods", "planet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "method 'planet' has no results" in err[0]
    assert "allowed: daf" in err[0]


def test_console_script_runs() -> None:
    out = subprocess.run([sys.executable, "-m", "daf.cli", "rollout", "--agent", "random",
                          "--episodes", "2", "--json"], capture_output=True, text=True,
                         check=True)
    assert json.loads(out.stdout)["agent"] == "random"
    # pybullet's build banner reaches neither stream
    assert "pybullet build time" not in out.stdout + out.stderr


def test_train_eval_resume_on_the_synthetic_env(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    args = ["train", "synthetic-fast", "--out", str(run),
            "--config.loop.total-episodes", "130", "--config.loop.eval-episodes", "3"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["episodes"] == 130 and "mean_success" in out
    assert (run / "config.json").is_file() and (run / "eval.csv").is_file()
    snapshots = sorted((run / "checkpoints").glob("model_*.pt"))
    assert snapshots and snapshots[-1].stat().st_size < 2_000_000
    # the same folder again is refused, without touching what is there
    before = (run / "checkpoints" / "latest.pt").read_bytes()
    assert main(args) == 2
    assert "already holds a run" in capsys.readouterr().err
    assert (run / "checkpoints" / "latest.pt").read_bytes() == before
    for ckpt in (run / "checkpoints" / "latest.pt", snapshots[-1]):
        assert main(["eval", "--checkpoint", str(ckpt), "--episodes", "2", "--json"]) == 0
        result = json.loads(capsys.readouterr().out)
        assert set(result["success"]) == {"chain"}
    # a planner ablation on the same model: overrides are applied and recorded
    assert main(["eval", "--checkpoint", str(snapshots[-1]), "--episodes", "2", "--json",
                 "--num-samples", "64", "--length-penalty", "0.2", "--tasks", "chain"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["planner_overrides"] == {"num_samples": 64, "length_penalty": 0.2}
    assert set(out["success"]) == {"chain"}
    assert main(["eval", "--checkpoint", str(snapshots[-1]), "--tasks", "red"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "task 'red' is not one of this run's tasks; allowed: chain" in err[0]
    assert main(["eval", "--checkpoint", str(snapshots[-1]), "--length-penalty", "-1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "planner.length_penalty must be >= 0" in err[0]
    assert main(["eval", "--checkpoint", str(snapshots[-1]), "--threads", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--threads must be at least 1, got 0" in err[0]
    threads = torch.get_num_threads()
    try:
        assert main(["eval", "--checkpoint", str(snapshots[-1]), "--episodes", "1",
                     "--threads", "2"]) == 0
        assert torch.get_num_threads() == 2
        # one thread unless --threads says otherwise, as daf train
        assert main(["eval", "--checkpoint", str(snapshots[-1]), "--episodes", "1"]) == 0
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(threads)
    capsys.readouterr()
    assert main(["train", "--resume", str(run)]) == 0  # already at its episode budget
    assert json.loads(capsys.readouterr().out)["episodes"] == 130


@pytest.mark.parametrize(
    "args, message",
    [
        (["train", "tool-use-xl"], "unknown configuration 'tool-use-xl'; nearest: tool-use"),
        (["train", "--preset", "stak"], "unknown configuration 'stak'; nearest: stack"),
        (["train", "--preset", "synthetic-fast", "--config.optim.batch-size", "-3"],
         "optim.batch_size must be a positive int"),
        (["train", "tool-use-paper", "--config.planner.horizon", "3"],
         "shorter than the 5-step skeleton"),
        (["train", "--resume", "/tmp"], "not a daf run folder"),
        (["train", "--resume", "/tmp", "--threads", "0"], "--threads must be at least 1, got 0"),
        (["train", "--preset", "synthetic-fast", "--config.seed", "-1"],
         "seed must be an int in [0, 2^32), got -1"),
        (["eval", "--checkpoint", "/nonexistent/model.pt"], "no checkpoint at"),
        (["experiment", "synthetic", "--seeds", "0", "-2", "--runs", "/nonexistent/runs"],
         "--seeds must be ints in [0, 2^32), got [-2]"),
    ],
)
def test_train_and_eval_errors_are_one_line(args: list[str], message: str, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    if "--resume" not in args and args[0] == "train":
        args = [*args, "--out", str(tmp_path / "r")]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_eval_of_a_corrupt_checkpoint_is_one_line(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "model.pt"
    bad.write_bytes(b"not a checkpoint")
    assert main(["eval", "--checkpoint", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "corrupt checkpoint" in err[0]


def test_rollout_of_the_kitchen_oracle_and_skeleton(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["rollout", "--env", "kitchen", "--task", "get-tea", "--agent", "oracle",
                 "--episodes", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["success_rate"] == 1.0
    assert main(["rollout", "--env", "kitchen", "--task", "get-tea", "--agent",
                 "plan-skeleton", "--episodes", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["episodes"] == 2
    assert main(["rollout", "--env", "synthetic", "--agent", "oracle"]) == 2
    assert "no oracle for the synthetic env" in capsys.readouterr().err


def test_configs_lists_prints_and_refuses(capsys: pytest.CaptureFixture[str]) -> None:
    from daf.configs import CONFIGS

    assert main(["configs"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == len(CONFIGS) and lines[0].startswith("tool-use ")
    assert main(["configs", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [c["name"] for c in listed][:2] == ["tool-use", "stack"]
    assert set(listed[0]) == {"name", "kind", "description"}
    assert main(["configs", "stack"]) == 0
    cfg = json.loads(capsys.readouterr().out)
    assert cfg["loop"]["archive_prob"] == 0.5 and cfg["env"]["task"] == "tool-use-stack"
    assert main(["configs", "stakc"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown configuration 'stakc'; nearest: stack" in err[0]


def test_train_takes_the_name_anywhere_and_the_preset_alias(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from daf import cli

    seen: list[cli.Train] = []

    def record(cmd: cli.Train) -> int:
        seen.append(cmd)
        return 0

    monkeypatch.setattr(cli, "run_train", record)
    monkeypatch.setitem(cli.COMMANDS, "train", (cli.Train, cli.run_train))
    out = str(tmp_path / "r")
    assert main(["train", "stack", "--out", out]) == 0
    assert main(["train", "--out", out, "--config.seed", "3", "stack"]) == 0
    assert main(["train", "--preset", "stack", "--out", out]) == 0
    assert main(["train", "--out", out]) == 0
    stack = [c.config for c in seen[:3]]
    assert all(c.loop.archive_prob == 0.5 for c in stack)
    assert stack[1].seed == 3 and stack[0].seed == 0
    assert seen[3].name == "tool-use" and seen[3].config.loop.affordance_probes == 4


def test_help_lists_every_command_with_a_line(capsys: pytest.CaptureFixture[str]) -> None:
    from daf.cli import COMMANDS

    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in COMMANDS:
        assert any(line.split()[:1] == [name] and len(line.split()) > 2
                   for line in out.splitlines()), name


def test_eval_moves_a_progress_bar_per_episode(monkeypatch: pytest.MonkeyPatch,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    from daf.cli import packaged_checkpoint
    from daf.cli import train as train_cmd

    updates: list[int] = []

    class Bar:
        def update(self, n: int) -> None:
            updates.append(n)

        def close(self) -> None:
            updates.append(-1)

    monkeypatch.setattr(train_cmd, "progress_bar", lambda total, desc: Bar())
    assert main(["eval", "--checkpoint", str(packaged_checkpoint()),
                 "--episodes", "2", "--json"]) == 0
    tasks = json.loads(capsys.readouterr().out)["success"]
    assert updates == [1] * (2 * len(tasks)) + [-1]  # one tick per episode, then closed
