"""``daf eval --split``: which seeds it plays, what it records, what it refuses."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest

from daf.cli import main
from daf.training.collector import SerialCollector
from daf.training.seeds import TEST, VALIDATION

DEMO = str(Path(__file__).parents[1] / "src" / "daf" / "assets" / "tool_use_demo.pt")


@pytest.fixture
def played(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The env seeds the evaluation's collector is given."""
    seeds: list[int] = []
    collect = SerialCollector.collect

    def spy(self: SerialCollector, policy: Any, batch: Sequence[int],
            task: str | None = None, progress: Any = None) -> Any:
        seeds.extend(batch)
        return collect(self, policy, batch, task, progress)

    monkeypatch.setattr(SerialCollector, "collect", spy)
    return seeds


def test_the_test_split_plays_and_records_the_test_seeds(
        tmp_path: Path, played: list[int], capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "test" / "tool-use-demo-seed0.json"
    assert main(["eval", "--checkpoint", DEMO, "--split", "test", "--episodes", "2",
                 "--tasks", "red", "--threads", "1", "--json", "--out", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert played == [TEST.first, TEST.first + 1]
    written = json.loads(out.read_text())
    assert written == printed
    assert written["split"] == "test" and written["seeds"] == [3_000_000, 3_000_001]
    assert len(written["episode_success"]["red"]) == 2
    assert written["success"]["red"] == sum(written["episode_success"]["red"]) / 2
    assert written["model_episodes"] == 1000


def test_the_default_is_the_validation_split_and_seed_overrides_within_it(
        played: list[int], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", "--checkpoint", DEMO, "--episodes", "1", "--tasks", "red",
                 "--threads", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["split"] == "validation" and out["seeds"] == [1_000_000, 1_000_000]
    assert main(["eval", "--checkpoint", DEMO, "--episodes", "1", "--tasks", "red",
                 "--threads", "1", "--json", "--seed", "1500000"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["seeds"] == [1_500_000, 1_500_000]
    assert played == [VALIDATION.first, 1_500_000]


@pytest.mark.parametrize("args, message", [
    (["--split", "test", "--seed", "3000000"],
     "--seed applies to --split validation only; the test seeds are fixed (3000000..)"),
    (["--seed", "1999999", "--episodes", "2"],
     "must keep the episodes within the validation seeds [1000000, 2000000), got seed "
     "1999999 and 2 episodes"),
    (["--seed", "3000000"], "within the validation seeds"),
    (["--split", "train"], "--split must be one of validation, test, got 'train'"),
])
def test_seeds_outside_the_split_are_refused_in_one_line(
        args: list[str], message: str, played: list[int],
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", "--checkpoint", DEMO, *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert played == []


def test_a_run_whose_evaluation_reaches_the_test_seeds_is_refused_in_one_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "synthetic-fast", "--out", str(tmp_path / "r"),
                 "--config.loop.eval-seed", str(TEST.first - 10)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the test seeds start there" in err[0], err
    assert not (tmp_path / "r").exists()
