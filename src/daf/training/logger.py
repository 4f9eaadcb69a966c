"""Scalar logs of a run: one CSV per group plus TensorBoard, both resumable."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

from torch.utils.tensorboard import SummaryWriter

STEP = "episodes"


class ScalarLogger:
    """Writes ``{group}.csv`` rows and TensorBoard scalars ``group/name`` at a global step.

    ``resume_step`` drops rows logged after that step by an interrupted run (CSV rows and
    TensorBoard events alike), so a resumed run's logs match an uninterrupted one.
    """

    def __init__(self, run_dir: Path, resume_step: int | None = None) -> None:
        self.run_dir = run_dir
        self._columns: dict[str, list[str]] = {}
        if resume_step is not None:
            for path in run_dir.glob("*.csv"):
                self._truncate(path, resume_step)
        self.writer = SummaryWriter(str(run_dir / "tb"), purge_step=resume_step)

    @staticmethod
    def _rewrite(path: Path, fields: list[str], rows: list[dict[str, str]]) -> None:
        """Replace ``path`` by ``rows`` under the header ``fields`` (columns a row lacks stay
        empty), through a temporary file so an interruption loses nothing."""
        tmp = path.with_suffix(".csv.tmp")
        with tmp.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=fields)
            writer.writeheader()
            writer.writerows(rows)
        tmp.replace(path)

    @classmethod
    def _truncate(cls, path: Path, step: int) -> None:
        rows = read_csv(path)
        if rows:
            cls._rewrite(path, list(rows[0]), [r for r in rows if int(r[STEP]) <= step])

    def log(self, group: str, step: int, values: dict[str, Any]) -> None:
        row = {STEP: step, **values}
        path = self.run_dir / f"{group}.csv"
        if group not in self._columns:
            if path.exists() and path.stat().st_size > 0:
                with path.open(newline="") as f:
                    self._columns[group] = next(csv.reader(f))
            else:
                self._columns[group] = list(row)
                with path.open("w", newline="") as f:
                    csv.writer(f).writerow(self._columns[group])
        new = [k for k in row if k not in self._columns[group]]
        if new:  # a column this file has not seen (a run resumed by newer code)
            self._rewrite(path, self._columns[group] + new, read_csv(path))
            self._columns[group] += new
        with path.open("a", newline="") as f:
            csv.DictWriter(f, fieldnames=self._columns[group]).writerow(row)
        for name, value in values.items():
            self.writer.add_scalar(f"{group}/{name}", float(value), step)

    def close(self) -> None:
        self.writer.close()


def read_csv(path: Path) -> list[dict[str, str]]:
    """The rows of a log CSV (for reports and tests)."""
    with path.open(newline="") as f:
        return list(csv.DictReader(f))
