"""The test summary (mean, std, hierarchical bootstrap interval) and the results table,
from hand-made per-run files; ``daf test-eval`` and ``daf table`` on them."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from daf.cli import main
from daf.errors import DafError
from daf.experiments.testset import (
    PAPER,
    hierarchical_bootstrap,
    results_table,
    write_test_summary,
)
from daf.training.seeds import TEST

DEMO = Path(__file__).parents[2] / "src" / "daf" / "assets" / "tool_use_demo.pt"


def _successes(rate: float, n: int) -> list[int]:
    k = round(rate * n)
    return [1] * k + [0] * (n - k)


def write_run(folder: Path, name: str, per_task: dict[str, list[int]],
              model_episodes: int = 1000) -> Path:
    """A per-run file as ``daf eval --split test --out`` writes it."""
    n = len(next(iter(per_task.values())))
    path = folder / "test" / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({
        "checkpoint": "x.pt", "split": "test", "seeds": [TEST.first, TEST.first + n - 1],
        "success": {t: float(np.mean(v)) for t, v in per_task.items()},
        "episodes_per_task": n, "model_episodes": model_episodes,
        "episode_success": per_task}))
    return path


def _summary(folder: Path) -> dict:
    return json.loads(write_test_summary(folder).read_text())


def test_mean_std_and_interval_over_seeds_and_episodes(tmp_path: Path) -> None:
    for k, rate in enumerate((0.8, 0.9, 1.0)):
        write_run(tmp_path, f"daf-seed{k}", {"red": _successes(rate, 20),
                                             "blue": [1] * 20})
    s = _summary(tmp_path)["daf"]
    red = s["red"]
    assert red["success"] == pytest.approx(0.9) and red["std"] == pytest.approx(0.1)
    assert red["per_seed"] == pytest.approx([0.8, 0.9, 1.0]) and red["run_seeds"] == [0, 1, 2]
    assert red["seeds"] == 3 and red["episodes_per_seed"] == 20 and red["episodes"] == 1000
    lo, hi = red["ci95"]
    assert lo < 0.9 < hi and hi <= 1.0 and lo > 0.6
    assert "seeds, then episodes" in red["ci_method"]
    # all successes: a degenerate interval at 1
    assert s["blue"]["success"] == 1.0 and s["blue"]["std"] == 0.0
    assert s["blue"]["ci95"] == [1.0, 1.0]
    # reproducible: the bootstrap's generator is seeded
    assert _summary(tmp_path)["daf"]["red"]["ci95"] == [lo, hi]


def test_the_interval_shrinks_with_more_episodes_and_widens_with_seed_spread() -> None:
    def width(success: np.ndarray) -> float:
        lo, hi = hierarchical_bootstrap(success)
        assert lo <= success.mean() <= hi
        return hi - lo

    few = np.array([_successes(0.7, 20)] * 3, dtype=float)
    many = np.array([_successes(0.7, 200)] * 3, dtype=float)
    assert width(many) < 0.5 * width(few)
    spread = np.array([_successes(0.5, 200), _successes(0.7, 200), _successes(0.9, 200)],
                      dtype=float)
    assert width(spread) > 2 * width(many)  # the seeds' spread counts, not only episodes


def test_one_seed_reduces_to_the_episodes_and_says_so(tmp_path: Path) -> None:
    write_run(tmp_path, "demo-seed0", {"red": _successes(0.5, 100)})
    red = _summary(tmp_path)["demo"]["red"]
    assert red["std"] is None and red["seeds"] == 1
    assert "episodes only (one seed)" in red["ci_method"]
    # the binomial interval 0.5 +- 1.96 sqrt(0.25 / 100)
    assert red["ci95"] == pytest.approx([0.402, 0.598], abs=0.015)


def test_the_table_rows_come_from_the_summaries(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    stack = tmp_path / "stack"
    for k in range(3):
        write_run(stack, f"stack-seed{k}", {"stack": _successes(0.5 + 0.1 * k, 20)}, 1500)
    for k in range(2):
        write_run(stack, f"stack-paper-seed{k}", {"stack": _successes(0.2, 20)}, 1500)
    write_run(tmp_path / "shipped", "demo-seed0", {"red": [1] * 10}, 1000)
    summaries = [write_test_summary(stack), write_test_summary(tmp_path / "shipped")]
    table = results_table(summaries)
    lines = table.splitlines()
    assert lines[0] == "| experiment | task | paper | `stack` | `stack-paper` | `demo` | source |"
    assert len(lines) == 4
    written = json.loads(summaries[0].read_text())
    lo, hi = written["stack"]["stack"]["ci95"]
    plo, phi = written["stack-paper"]["stack"]["ci95"]
    assert lines[2] == (f"| stack | stack | {PAPER[('stack', 'stack')]} | 0.60 ± 0.10 "
                        f"[{lo:.2f}, {hi:.2f}] (3 seeds × 20 episodes, trained 1500) | "
                        f"0.20 ± 0.00 [{plo:.2f}, {phi:.2f}] (2 seeds × 20 episodes, trained 1500; "
                        f"fewer than 3 seeds) | — | `{summaries[0]}` |")
    assert lines[3].startswith("| shipped | red | — | — | — | 1.00 ± — [1.00, 1.00] (1 seed × ")
    out = tmp_path / "table.md"
    assert main(["table", "--results", str(tmp_path), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert printed == out.read_text()
    assert sorted(printed.splitlines()[2:]) == sorted(results_table(
        sorted(tmp_path.glob("*/test_summary.json"))).splitlines()[2:])


@pytest.mark.parametrize("content, message", [
    ("{not json", "not valid JSON"),
    ('{"split": "validation", "episode_success": {"red": [1]}}', "split is 'validation'"),
    ('{"split": "test", "episode_success": {"red": [0.5]}}', "list of 0/1"),
    ('{"split": "test", "seeds": [1000000, 1000000], "episode_success": {"red": [1]}}',
     "on test seeds [3000000, 3000000], got seeds [1000000, 1000000]"),
])
def test_a_malformed_run_file_is_one_line(content: str, message: str, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "exp" / "test").mkdir(parents=True)
    (tmp_path / "exp" / "test" / "daf-seed0.json").write_text(content)
    with pytest.raises(DafError, match="daf-seed0.json: "):
        write_test_summary(tmp_path / "exp")
    assert main(["test-eval", "exp", "--results", str(tmp_path),
                 "--runs", str(tmp_path / "runs")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "exp" / "test_summary.json").exists()


@pytest.mark.parametrize("args, message", [
    (["test-eval", "nothing"], "no runs with checkpoints in"),
    (["table", "nothing"], "no file at"),
    (["table"], "no test_summary.json under"),
])
def test_missing_files_are_one_line(args: list[str], message: str, tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*args, "--results", str(tmp_path / "results"),
                 *(["--runs", str(tmp_path / "runs")] if args[0] == "test-eval" else [])]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_a_malformed_summary_and_a_misnamed_run_file_are_one_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "exp").mkdir()
    (tmp_path / "exp" / "test_summary.json").write_text('{"daf": {"red": {"success": 1}}}')
    assert main(["table", "exp", "--results", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a test summary" in err[0]
    write_run(tmp_path / "other", "daf-seed0", {"red": [1]}).rename(
        tmp_path / "other" / "test" / "daf.json")
    with pytest.raises(DafError, match="is named <config>-seed<k>.json"):
        write_test_summary(tmp_path / "other")


def test_test_eval_evaluates_each_run_once(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    ckpt = tmp_path / "runs" / "exp" / "demo-seed3" / "checkpoints" / "latest.pt"
    ckpt.parent.mkdir(parents=True)
    shutil.copy(DEMO, ckpt)
    args = ["test-eval", "exp", "--episodes", "1", "--threads", "1",
            "--runs", str(tmp_path / "runs"), "--results", str(tmp_path / "results")]
    assert main(args) == 0
    run_file = tmp_path / "results" / "exp" / "test" / "demo-seed3.json"
    written = json.loads(run_file.read_text())
    assert written["split"] == "test" and written["seeds"] == [TEST.first, TEST.first]
    summary = json.loads((tmp_path / "results" / "exp" / "test_summary.json").read_text())
    assert set(summary["demo"]) == {"red", "blue"}
    assert summary["demo"]["red"]["run_seeds"] == [3]
    before = run_file.read_text()
    capsys.readouterr()
    assert main(args) == 0
    assert "kept" in capsys.readouterr().out and run_file.read_text() == before


def test_the_committed_summaries_and_the_readme_rows_come_from_the_run_files(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    root = Path(__file__).parents[2]
    monkeypatch.chdir(root)
    summaries = sorted(Path("results").glob("*/test_summary.json"))
    assert summaries  # the shipped model's, at least
    for path in summaries:
        copy = tmp_path / path.parent.name
        shutil.copytree(path.parent / "test", copy / "test")
        assert write_test_summary(copy).read_text() == path.read_text()
    rows = results_table(summaries)
    assert rows in (root / "README.md").read_text()
    assert rows == (root / "results" / "test_table.md").read_text()
