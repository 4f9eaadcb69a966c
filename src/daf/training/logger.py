"""Scalar logs of a run: one CSV per group plus TensorBoard, both resumable.

Every CSV row is written by replacing the whole file atomically
(:func:`~daf.training.runfolder.atomic_write`), so a CSV always ends in a complete row. At
a resume from the checkpoint at step N each CSV keeps its complete rows at steps <= N and
the TensorBoard event files are merged into one that keeps every scalar at steps <= N:
the resumed run logs the steps after N again, so the logs of a run resumed any number of
times hold what an uninterrupted run's hold, once each.
"""

from __future__ import annotations

import csv
import io
import shutil
from pathlib import Path
from typing import Any

from torch.utils.tensorboard import SummaryWriter

from daf.training.runfolder import atomic_write, atomic_write_text, write_error

STEP = "episodes"
TB_DIR = "tb"
LOG_GROUPS = ("seed", "train", "eval")
"""The groups the training loop logs (``seed.csv``, ``train.csv``, ``eval.csv``)."""
MERGED_EVENTS = "events.out.tfevents.0000000000.daf-merged"
"""The event file a resume merges the earlier ones into; its name sorts before the event
files TensorBoard's writer names by time, so readers see its steps first."""


class ScalarLogger:
    """Writes ``{group}.csv`` rows and TensorBoard scalars ``group/name`` at a global step.

    ``resume_step`` drops what an interrupted run logged after that step (CSV rows, a torn
    last line, TensorBoard events), so a resumed run's logs match an uninterrupted one.
    """

    def __init__(self, run_dir: Path, resume_step: int | None = None) -> None:
        self.run_dir = run_dir
        self._tables: dict[str, tuple[list[str], list[dict[str, Any]]]] = {}
        if resume_step is not None:
            for path in sorted(run_dir.glob("*.csv")):
                truncate_csv(path, resume_step)
            merge_events(run_dir / TB_DIR, resume_step)
        try:
            self.writer = SummaryWriter(str(run_dir / TB_DIR))
        except OSError as err:
            raise write_error(run_dir / TB_DIR, err) from None

    def _table(self, group: str) -> tuple[list[str], list[dict[str, Any]]]:
        if group not in self._tables:
            path = self.run_dir / f"{group}.csv"
            fields, rows = read_table(path) if path.exists() else ([], [])
            self._tables[group] = (fields, rows)
        return self._tables[group]

    def log(self, group: str, step: int, values: dict[str, Any]) -> None:
        row = {STEP: step, **values}
        fields, rows = self._table(group)
        fields += [k for k in row if k not in fields]  # a column this file has not seen
        rows.append(row)
        write_table(self.run_dir / f"{group}.csv", fields, rows)
        for name, value in values.items():
            self.writer.add_scalar(f"{group}/{name}", float(value), step)

    def flush(self) -> None:
        """Put the TensorBoard events logged so far on disk (before each checkpoint: a
        resume keeps the events up to it and does not log them again)."""
        self.writer.flush()

    def close(self) -> None:
        self.writer.close()


def write_table(path: Path, fields: list[str], rows: list[dict[str, Any]]) -> None:
    """Replace ``path`` by ``rows`` under the header ``fields`` (columns a row lacks stay
    empty), atomically."""
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=fields)
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(path, out.getvalue())


def read_table(path: Path) -> tuple[list[str], list[dict[str, Any]]]:
    """The header and the complete rows of a log CSV: a last line without its newline (a
    write cut short) and a row with another number of fields than the header are left
    out."""
    text = path.read_text(errors="replace")
    lines = text.splitlines(keepends=True)
    complete = [ln for ln in lines if ln.endswith("\n")]
    parsed = list(csv.reader(complete))
    if not parsed:
        return [], []
    fields = parsed[0]
    rows = [dict(zip(fields, r, strict=True)) for r in parsed[1:] if len(r) == len(fields)]
    return fields, rows


def truncate_csv(path: Path, step: int) -> None:
    """Keep the complete rows of ``path`` logged at steps <= ``step``."""
    fields, rows = read_table(path)
    kept = []
    for r in rows:
        try:
            at = int(r[STEP])
        except (KeyError, ValueError):
            continue
        if at <= step:
            kept.append(r)
    if fields:
        write_table(path, fields, kept)
    else:
        atomic_write_text(path, "")


def merge_events(tb_dir: Path, step: int) -> None:
    """Merge the TensorBoard event files of ``tb_dir`` into one (:data:`MERGED_EVENTS`)
    holding every scalar logged at steps <= ``step``, the last value read for a tag and
    step where several files hold it, and remove the others."""
    files = sorted(tb_dir.glob("*tfevents*")) if tb_dir.is_dir() else []
    files = [f for f in files if not f.name.endswith(".tmp")]
    if not files:
        return
    from tensorboard.backend.event_processing.event_file_loader import RawEventFileLoader
    from tensorboard.compat.proto.event_pb2 import Event
    from tensorboard.compat.proto.summary_pb2 import Summary
    from tensorboard.summary.writer.record_writer import RecordWriter

    kept: dict[tuple[int, str], tuple[float, Any]] = {}
    first_wall = None
    for path in files:
        for record in RawEventFileLoader(str(path)).Load():  # as written, not migrated
            event = Event.FromString(record)
            if first_wall is None:
                first_wall = event.wall_time
            if not event.HasField("summary") or event.step > step:
                continue
            for value in event.summary.value:
                kept[(event.step, value.tag)] = (event.wall_time, value)

    def write(f: Any) -> None:
        records = RecordWriter(f)
        head = Event(wall_time=first_wall or 0.0, file_version="brain.Event:2")
        records.write(head.SerializeToString())
        for (at, _tag), (wall, value) in sorted(kept.items(), key=lambda kv: kv[0]):
            event = Event(wall_time=wall, step=at, summary=Summary(value=[value]))
            records.write(event.SerializeToString())

    target = tb_dir / MERGED_EVENTS
    atomic_write(target, write)
    for path in files:
        if path != target:
            path.unlink(missing_ok=True)


def clear_logs(run_dir: Path) -> None:
    """Remove the logs of ``run_dir`` (the CSVs of :data:`LOG_GROUPS`, TensorBoard's
    folder): what a run killed before its first checkpoint leaves and a restart replaces."""
    for group in LOG_GROUPS:
        (run_dir / f"{group}.csv").unlink(missing_ok=True)
    shutil.rmtree(run_dir / TB_DIR, ignore_errors=True)


def read_csv(path: Path) -> list[dict[str, str]]:
    """The rows of a log CSV (for reports and tests)."""
    with path.open(newline="") as f:
        return list(csv.DictReader(f))
