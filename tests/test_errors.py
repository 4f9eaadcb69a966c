"""A script's user error is one line and status 2; a bug still shows its traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from daf.errors import DafError, is_user_error, run_reporting, run_script
from daf.training.checkpoint import CheckpointError

ROOT = Path(__file__).resolve().parents[1]


def test_user_errors_are_daf_value_errors() -> None:
    assert is_user_error(DafError("x"))
    assert is_user_error(CheckpointError("x"))
    assert not is_user_error(ValueError("x"))
    assert not is_user_error(KeyError("x"))


def test_run_script_turns_a_user_error_into_one_line(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "argv", ["probe.py"])

    def main() -> None:
        raise CheckpointError("no checkpoint at x.pt; expected a file written by daf train")

    with pytest.raises(SystemExit) as info:
        run_script(main)
    assert info.value.code == 2
    assert capsys.readouterr().err == (
        "probe.py: error: no checkpoint at x.pt; expected a file written by daf train\n")


def test_run_script_lets_a_bug_through() -> None:
    def main() -> None:
        raise ValueError("not daf's own: a bug")

    with pytest.raises(ValueError, match="a bug"):
        run_script(main)


def test_run_reporting_gives_the_status_and_names_an_interrupt(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert run_reporting("daf train", lambda: 3) == 3
    assert run_reporting("daf train", lambda: None) == 0

    def interrupted() -> None:
        raise KeyboardInterrupt

    assert run_reporting("daf train", interrupted) == 130
    assert capsys.readouterr().err == "daf train: interrupted\n"


def test_every_benchmark_runs_through_run_script() -> None:
    files = sorted((ROOT / "benchmarks").glob("*.py"))
    texts = {p.name: p.read_text() for p in files}
    mains = [name for name, text in texts.items() if '__name__ == "__main__"' in text]
    assert len(mains) >= 5
    assert [name for name in mains if "run_script(main)" not in texts[name]] == []


def test_a_script_given_a_missing_checkpoint_prints_one_line(tmp_path: Path) -> None:
    missing = tmp_path / "latest.pt"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "bench_num_samples.py"), str(missing)],
        capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if not line.startswith("pybullet build")]
    assert lines == [f"bench_num_samples.py: error: no checkpoint at {missing}; "
                     "expected a file written by daf train"]
    assert "Traceback" not in proc.stderr
