"""scripts/compare_eval_curves.py: paired curves of the same runs evaluated two ways."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from script_loader import SCRIPTS, load_script


def _run(folder: Path, rows: list[tuple[int, float, float]]) -> Path:
    folder.mkdir(parents=True)
    lines = ["episodes,success/red,success/blue,success/mean"]
    lines += [f"{e},{r},{b},{(r + b) / 2}" for e, r, b in rows]
    (folder / "eval.csv").write_text("\n".join(lines) + "\n")
    return folder


def test_the_pairs_are_counted_per_task_over_the_evaluations_both_sides_have(
        tmp_path: Path) -> None:
    compare = load_script("compare_eval_curves")
    base = [compare.read_run(_run(tmp_path / "b0", [(100, 0.0, 0.0), (200, 1.0, 0.5),
                                                    (300, 1.0, 0.5)])),
            compare.read_run(_run(tmp_path / "b1", [(100, 0.0, 0.0), (200, 0.5, 0.25),
                                                    (300, 1.0, 0.75)]))]
    other = [compare.read_run(_run(tmp_path / "o0", [(100, 1.0, 1.0), (200, 0.5, 0.75),
                                                     (300, 1.0, 0.5)])),
             compare.read_run(_run(tmp_path / "o1", [(100, 1.0, 1.0), (200, 0.5, 0.5)]))]
    result = compare.compare(base, other, from_episodes=200)
    # 300 is missing from one run of `other`, 100 is before from_episodes: only 200 counts
    assert [r["episodes"] for r in result["blue"]["points"]] == [200]
    assert (result["blue"]["rose"], result["blue"]["same"], result["blue"]["fell"]) == (2, 0, 0)
    assert (result["red"]["rose"], result["red"]["same"], result["red"]["fell"]) == (0, 1, 1)
    assert result["blue"]["base_mean"] == pytest.approx(0.375)
    assert result["blue"]["other_mean"] == pytest.approx(0.625)
    assert result["red"]["points"][0]["base_std"] == pytest.approx(0.25)
    with pytest.raises(ValueError, match="same number of runs"):
        compare.compare(base, other[:1])


def test_the_script_writes_the_figure_and_the_record_and_refuses_unpaired_runs(
        tmp_path: Path) -> None:
    b = _run(tmp_path / "b0", [(100, 0.5, 0.0), (200, 1.0, 0.5)])
    o = _run(tmp_path / "o0", [(100, 0.5, 0.5), (200, 1.0, 1.0)])
    out = tmp_path / "figs" / "paired"
    script = str(SCRIPTS / "compare_eval_curves.py")
    done = subprocess.run([sys.executable, script, "--base", str(b), "--other", str(o),
                           "--labels", "N = 1000", "N = 3000", "--out", str(out)],
                          capture_output=True, text=True, check=True)
    assert "blue: N = 1000 0.250 -> N = 3000 0.750" in done.stdout
    record = json.loads((tmp_path / "figs" / "paired.json").read_text())
    assert record["tasks"]["blue"]["rose"] == 2 and record["labels"] == ["N = 1000", "N = 3000"]
    assert (tmp_path / "figs" / "paired.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = subprocess.run([sys.executable, script, "--base", str(b), "--other", str(o), str(b),
                          "--out", str(out)], capture_output=True, text=True)
    assert bad.returncode != 0
    assert bad.stderr.strip().splitlines() == [
        "error: --base has 1 runs and --other 2; give the same runs in the same order"]
    missing = subprocess.run([sys.executable, script, "--base", str(tmp_path), "--other", str(o),
                              "--out", str(out)], capture_output=True, text=True)
    assert missing.returncode != 0 and "no eval.csv in" in missing.stderr
