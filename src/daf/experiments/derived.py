"""Data derived from snapshots, cached beside the figures drawn from it.

The plan-score heatmaps and the calibration diagram re-run a model (and, for calibration,
the env) on the committed snapshots; that takes minutes on a laptop CPU. What they compute
is written next to the PNG (``plan_scores.npz``, ``calibration.json``) with a key: the
settings used and the SHA-256 of every snapshot file read. ``daf plot`` redraws from that
file while the key still matches and recomputes (and rewrites it) when a snapshot or a
setting changed, or when asked to (``daf plot NAME --recompute``, e.g. after a change to
the planner's code, which the key cannot see).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from pathlib import Path
from typing import Any


def file_digest(path: Path) -> str:
    """SHA-256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def cache_key(settings: dict[str, Any], files: dict[str, list[Path]]) -> str:
    """A canonical JSON string of ``settings`` and the digest of every file, by group."""
    digests = {group: [[p.name, file_digest(p)] for p in paths] for group, paths in files.items()}
    return json.dumps({"settings": settings, "files": digests}, sort_keys=True)


def atomic_write(path: Path, data: bytes | str) -> None:
    """Write ``path`` through a temporary file and ``os.replace``: readers (and other sweep
    processes) never see a torn file, and an interrupted write leaves the old one intact."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    if isinstance(data, str):
        tmp.write_text(data)
    else:
        tmp.write_bytes(data)
    os.replace(tmp, path)


def save_figure(fig: Any, path: Path, dpi: int) -> Path:
    """Save a matplotlib figure as PNG atomically (an interrupted plot keeps the old PNG),
    cropped to what is drawn, legends outside the axes included."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")  # legends outside the axes
    atomic_write(path, buf.getvalue())
    return path
