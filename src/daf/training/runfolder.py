"""The files of a run folder: atomic writes, the lock of the process training in it, and
what a start or a resume finds there.

Every file a run writes itself (checkpoints, model snapshots, ``config.json``, the CSV
logs, the TensorBoard file rebuilt at a resume) goes through :func:`atomic_write`: the
data goes to a temporary file beside the target, is flushed to disk and moved into place
with ``os.replace``, so a reader or a later resume sees the old file or the new one, never
part of one. A failed write removes its temporary file and ends in one line
(:class:`RunFolderError`), a full disk or a read-only folder included.
"""

from __future__ import annotations

import errno
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from daf.errors import DafError

LOCK_FILE = "train.lock"
TMP_SUFFIX = ".tmp"


class RunFolderError(DafError):
    """A run folder that cannot be written, is in use, or holds another run (one line)."""


def describe_os_error(err: OSError) -> str:
    """``err`` as a short phrase: its message and its errno name (``ENOSPC``)."""
    name = errno.errorcode.get(err.errno or 0, "")
    text = err.strerror or str(err) or type(err).__name__
    return f"{text} ({name})" if name else text


def write_error(path: Path, err: OSError) -> RunFolderError:
    """The one-line error of a failed write of ``path``."""
    hint = ""
    if err.errno in (errno.ENOSPC, errno.EDQUOT):
        hint = "; free some space and resume the run with daf train --resume"
    elif err.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
        hint = "; the run folder must be writable"
    return RunFolderError(f"cannot write {path}: {describe_os_error(err)}{hint}")


def make_dir(path: Path) -> None:
    """``mkdir -p path``, an OSError ending in one line."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise write_error(path, err) from None


def atomic_write(path: Path, write: Callable[[IO[bytes]], object]) -> None:
    """Replace ``path`` by what ``write`` writes to the binary file it is given.

    The data goes to ``<path>.tmp``, is flushed and synced, then renamed onto ``path``
    (``os.replace``): whatever stops the process, ``path`` holds its old contents or the
    new ones. On any failure the temporary file is removed; an OSError (a full disk, a
    read-only folder) raises :class:`RunFolderError`.
    """
    make_dir(path.parent)
    tmp = path.with_name(path.name + TMP_SUFFIX)
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as err:
        with _quiet():
            tmp.unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise write_error(path, err) from None
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """:func:`atomic_write` of ``text`` (UTF-8)."""
    data = text.encode()
    atomic_write(path, lambda f: f.write(data))


@contextmanager
def _quiet() -> Iterator[None]:
    try:
        yield
    except OSError:
        pass


def remove_temporaries(folder: Path) -> None:
    """Remove the ``*.tmp`` files a killed write left in ``folder`` and below."""
    for tmp in folder.rglob(f"*{TMP_SUFFIX}"):
        with _quiet():
            tmp.unlink()


@contextmanager
def run_lock(run_dir: Path) -> Iterator[None]:
    """Hold the lock of ``run_dir`` (``train.lock``, an ``flock`` with the holder's pid in
    it) for the block; another process holding it raises :class:`RunFolderError` naming
    that process. The lock goes with the process however it ends."""
    import fcntl

    make_dir(run_dir)
    path = run_dir / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as err:
        raise write_error(path, err) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "unknown"
            raise RunFolderError(
                f"run folder {run_dir} is in use by another daf train (pid {holder}); "
                "wait for it to end or stop it first") from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        except OSError as err:
            raise write_error(path, err) from None
        yield
    finally:
        os.close(fd)  # releases the flock
