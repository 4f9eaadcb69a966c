"""The README's main command: a trained DAF agent plans in Tool-Use out of the box."""

from __future__ import annotations

from pathlib import Path

import pytest

import daf
from daf.agents.daf_agent import DAFAgent
from daf.cli import main, packaged_checkpoint
from daf.rollout import run_episodes


def test_the_packaged_checkpoint_is_small_and_loads() -> None:
    path = packaged_checkpoint()
    assert path.is_file() and path.stat().st_size < 5_000_000
    agent = DAFAgent(path)
    assert agent.config.env.domain == "tool-use"


def test_the_packaged_agent_solves_red_episodes() -> None:
    env = daf.make("tool-use", task="red")
    summary = run_episodes(env, DAFAgent(packaged_checkpoint(), seed=0), episodes=5,
                           seed=2_000_000)
    env.close()
    assert summary.success_rate >= 0.6


def test_demo_command_writes_a_video(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    video = tmp_path / "demo.gif"
    assert main(["demo", "--task", "red", "--episodes", "1", "--video", str(video)]) == 0
    out = capsys.readouterr().out
    assert "episode 0" in out and "grasp(tool)" in out
    assert video.stat().st_size > 10_000


def test_demo_with_a_foreign_checkpoint_is_one_line(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "x.pt"
    bad.write_text("nope")
    assert main(["demo", "--checkpoint", str(bad)]) == 2
    assert "corrupt checkpoint" in capsys.readouterr().err




def packaged_names() -> tuple[str, ...]:
    import daf

    env = daf.make("tool-use")
    try:
        return env.library.names
    finally:
        env.close()


def test_demo_marks_the_skills_the_env_refused(capsys: pytest.CaptureFixture[str]) -> None:
    import re

    assert main(["demo", "--episodes", "2", "--video", "None"]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("episode")]
    assert len(lines) == 2
    for line in lines:
        steps = int(re.search(r" in (\d+) steps: ", line).group(1))  # type: ignore[union-attr]
        tried = line.split(" steps: ", 1)[1].rsplit(" (", 1)[0].split(" -> ")
        assert len(tried) == steps  # every step's skill, feasible or not
        names = set(packaged_names())
        assert all(t.removesuffix(" (infeasible)") in names for t in tried), tried
    # the shipped model's first blue episode (seed 0) tries grasps the env refuses
    assert "(infeasible)" in lines[0]
