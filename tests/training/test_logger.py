"""The scalar logger: CSV rows per group, truncated on resume, widened for new columns."""

from __future__ import annotations

from pathlib import Path

from daf.training.logger import ScalarLogger, read_csv


def test_a_resumed_log_keeps_its_rows_and_accepts_a_new_column(tmp_path: Path) -> None:
    log = ScalarLogger(tmp_path)
    for step in (10, 20, 30):
        log.log("train", step, {"loss": step / 10})
    log.close()
    log = ScalarLogger(tmp_path, resume_step=20)  # the row at 30 came after the checkpoint
    log.log("train", 30, {"loss": 3.5, "replays": 2})
    log.close()
    rows = read_csv(tmp_path / "train.csv")
    assert [r["episodes"] for r in rows] == ["10", "20", "30"]
    assert [r["loss"] for r in rows] == ["1.0", "2.0", "3.5"]
    assert [r["replays"] for r in rows] == ["", "", "2"]
    assert not list(tmp_path.glob("*.tmp"))
