from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from daf.cli import main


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
    ],
)
def test_user_errors_are_one_line(args: list[str], message: str,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_console_script_runs() -> None:
    out = subprocess.run([sys.executable, "-m", "daf.cli", "rollout", "--agent", "random",
                          "--episodes", "2", "--json"], capture_output=True, text=True,
                         check=True)
    assert json.loads(out.stdout)["agent"] == "random"
