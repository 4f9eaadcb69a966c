"""docs/own-domain.md end to end, at a small budget: the example's Sorting env checked,
trained, resumed, evaluated and demoed through the ``daf`` command, and trained from Python
with an env object."""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from daf.cli import main
from daf.configs import get_config
from daf.training import ConfigError, Trainer
from daf.training.checkpoint import load_policy, save_policy

ROOT = Path(__file__).resolve().parents[1]
SPEC = "examples.sorting.sorting_env:SortingEnv"
SMALL = ["--config.loop.total-episodes", "30", "--config.loop.seed-episodes", "20",
         "--config.loop.rollouts-per-iter", "5", "--config.loop.eval-every", "0",
         "--config.loop.eval-episodes", "2", "--config.loop.checkpoint-every", "10",
         "--config.optim.updates-per-iter", "5", "--config.planner.num-samples", "64",
         "--threads", "1"]


@pytest.fixture(autouse=True)
def from_the_repository_root(monkeypatch: pytest.MonkeyPatch) -> None:
    """The tutorial runs from the repository root (``module:Class`` looks in the cwd)."""
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(ROOT))])


def last_json(out: str) -> dict[str, Any]:
    return json.loads(out.strip().splitlines()[-1])  # type: ignore[no-any-return]


def test_the_tutorial_through_the_daf_command(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-env", SPEC, "--queries", "30"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == f"{SPEC}: 7 of 7 checks passed"

    run = tmp_path / "sorting"
    assert main(["train", "synthetic-fast", "--config.env.domain", SPEC,
                 "--config.env.task", "either", *SMALL, "--out", str(run)]) == 0
    summary = last_json(capsys.readouterr().out)
    assert summary["episodes"] == 30
    assert set(summary["success"]) == {"red", "blue"}
    env = json.loads((run / "config.json").read_text())["env"]
    # the lock chain's kwargs and step budget of synthetic-fast do not follow the env
    assert env == {"domain": SPEC, "task": "either", "step_budget": None, "kwargs": {}}

    assert main(["train", "--resume", str(run)]) == 0  # at its total already: loads, returns
    assert last_json(capsys.readouterr().out)["episodes"] == 30

    ckpt = run / "checkpoints" / "latest.pt"
    assert main(["eval", "--checkpoint", str(ckpt), "--episodes", "2", "--json"]) == 0
    result = last_json(capsys.readouterr().out)
    assert set(result["success"]) == {"red", "blue"}

    model = sorted((run / "checkpoints").glob("model_*.pt"))[-1]
    assert main(["demo", "--checkpoint", str(model), "--episodes", "2", "--video", "None"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("episode 0 (seed 0, task "), lines
    assert any(f"{s}(" in lines[0] for s in ("pick", "place", "in_bin")), lines
    assert lines[-1].startswith("success ") and "trained on either, 30 episodes" in lines[-1]

    # the same model in another env (a lock chain) is refused in one line naming both
    policy = load_policy(model)
    other = tmp_path / "other.pt"
    save_policy(other, replace(policy, config=replace(
        policy.config, env=replace(policy.config.env, domain="synthetic", task="chain",
                                          kwargs={"num_locks": 3}))))
    assert main(["eval", "--checkpoint", str(other), "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pick(red)" in err and "open(lock_0)" in err, err
    assert "observations (6,)" in err and "observations (5,)" in err  # sorting, 3 locks


def test_a_run_started_from_python_resumes_and_evaluates_through_the_command(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from examples.sorting.sorting_env import SortingEnv

    base = get_config("synthetic-fast")
    small = replace(base, env=replace(base.env, task="either"), loop=replace(
        base.loop, total_episodes=30, seed_episodes=20, eval_every=0, eval_episodes=2,
        checkpoint_every=10, torch_threads=1),
        optim=replace(base.optim, updates_per_iter=5),
        planner=replace(base.planner, num_samples=64))
    run = tmp_path / "py"
    trainer = Trainer(small, run, env=SortingEnv(task="either", reach=0.25))
    assert trainer.run(stop_after=25).episodes == 25
    env = json.loads((run / "config.json").read_text())["env"]
    # the env object's own spec and arguments, not synthetic-fast's lock chain
    assert env == {"domain": SPEC, "task": "either", "step_budget": None,
                   "kwargs": {"reach": 0.25}}
    assert main(["train", "--resume", str(run)]) == 0
    assert last_json(capsys.readouterr().out)["episodes"] == 30
    assert main(["eval", "--checkpoint", str(run / "checkpoints" / "latest.pt"),
                 "--episodes", "1"]) == 0

    # the README's old mistake: synthetic-fast's task is "chain", not one of the env's
    with pytest.raises(ConfigError, match="env.task 'chain' is not a task of SortingEnv; "
                                          "its tasks: red, blue, either"):
        Trainer(base, tmp_path / "bad", env=SortingEnv(task="red"))
    with pytest.raises(ConfigError, match="built for task 'red' but env.task is 'blue'"):
        Trainer(replace(base, env=replace(base.env, task="blue")), tmp_path / "bad",
                env=SortingEnv(task="red"))


def test_env_kwargs_of_another_env_on_the_command_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from daf.cli.train import Train, own_env

    base = get_config("synthetic-fast")
    mine = replace(base, env=replace(base.env, domain=SPEC, task="red"))
    assert own_env(Train(name="synthetic-fast", config=mine)).env == replace(
        mine.env, kwargs={}, step_budget=None)
    assert own_env(Train(name="synthetic-fast", config=mine,
                         env_kwargs='{"reach": 0.3}')).env.kwargs == {"reach": 0.3}
    assert own_env(Train(name="synthetic-fast", config=base)).env == base.env  # its own env
    line = ["train", "synthetic-fast", "--config.env.domain", SPEC, "--config.env.task", "red",
            "--out", str(tmp_path / "x")]
    assert main([*line, "--env-kwargs", "[1]"]) == 2
    assert main([*line, "--env-kwargs", '{"colour": 1}']) == 2
    assert main([*line[:3], "examples.sorting.sorting_env:Sorter", *line[4:]]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 3, err
    assert "--env-kwargs must be a JSON object" in err[0]
    assert "env.kwargs {\"colour\": 1} not accepted by" in err[1] and "colour" in err[1]
    assert "has no 'Sorter'; its SkillEnv classes: SortingEnv" in err[2]
    assert not (tmp_path / "x").exists()
