from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from daf.cli import main
from daf.configs import get_config
from daf.envs.synthetic import LockChainEnv
from daf.experiments.inspect import buffer_stats, read_training, read_validation
from daf.training import train
from daf.training.buffer import Episode, ReplayBuffer
from daf.training.checkpoint import load_checkpoint


def _episode(skills: list[int], feasible: list[float], task: int, success: bool) -> Episode:
    n = len(skills)
    return Episode(obs=np.zeros((n, 3), np.float32), skills=np.array(skills, np.int64),
                   params=np.zeros((n, 2), np.float32), feasible=np.array(feasible, np.float32),
                   task=task, success=success, env_steps=n)


def test_buffer_stats_count_goal_episodes_and_feasible_attempts() -> None:
    lib = LockChainEnv(task="chain", num_locks=2).library
    goal = lib.goal_skill("chain")
    buf = ReplayBuffer((3,), 2, capacity=100)
    buf.add([_episode([0, 1, goal], [1, 1, 1], 0, True),
             _episode([0, 0, 1], [0, 1, 0], 0, False),
             _episode([1, goal], [1, 0], 0, False)])  # a goal skill not afforded: no success
    tasks, skills = buffer_stats(buf.state_arrays(), lib)
    assert [(t.task, t.episodes, t.reached, t.goal_rows) for t in tasks] == [
        ("chain", 3, 1, None)]
    by_name = {s.name: (s.attempts, s.feasible) for s in skills}
    assert by_name[lib.names[0]] == (3, 2) and by_name[lib.names[1]] == (3, 2)
    assert lib.names[goal] not in by_name


def test_read_logs_take_the_last_and_best_evaluation_and_the_last_100_episodes(
        tmp_path: Path) -> None:
    (tmp_path / "eval.csv").write_text(
        "episodes,success/red,success/mean\n100,0.5,0.5\n200,0.9,0.9\n300,0.7,0.7\n")
    (tmp_path / "train.csv").write_text(
        "episodes,train_success/red\n" + "".join(f"{n},{n / 1000}\n" for n in range(10, 310, 10)))
    last, best = read_validation(tmp_path)
    assert last == {"red": 0.7} and best == {"red": (0.9, 200)}
    # rows 210..300: the last 100 episodes
    assert read_training(tmp_path)["red"] == pytest.approx(np.mean(np.arange(210, 310, 10)) / 1000)


def test_inspect_reports_a_trained_run_from_its_checkpoint(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = get_config("synthetic-fast")
    cfg = replace(cfg, loop=replace(cfg.loop, seed_episodes=30, total_episodes=40,
                                    eval_every=0, eval_episodes=2),
                  optim=replace(cfg.optim, updates_per_iter=5))
    run = tmp_path / "run"
    train(cfg, run)
    capsys.readouterr()
    assert main(["inspect", str(run), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    ckpt = load_checkpoint(run / "checkpoints" / "latest.pt")
    assert report["episodes"] == ckpt.counters["episodes"] == 40
    chain = report["buffer"]["chain"]
    assert chain["episodes"] == 40
    goal_rows = int((ckpt.buffer["skills"] == ckpt.library.goal_skill("chain")).sum())
    attempts = sum(s["attempts"] for s in report["skills"].values())
    assert attempts + goal_rows == len(ckpt.buffer["skills"])
    assert (run / "inspect_skills.png").stat().st_size > 2000
    assert main(["inspect", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not a daf run folder" in err[0]
