"""The one atomic file write: a hidden temporary name beside the target, fsync'd, renamed, and the
directory fsync'd, so a reader (or a restart after kill -9 or a power cut) sees the old file or
the whole new one, never half of it.

The temporary name starts with ``.tmp-`` so parquet dataset discovery and the checkpoint listing
skip it. This module imports nothing of parkzero's: every package writes through it.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO


def _fsync_dir(directory: Path) -> None:
    # The rename is durable only once the directory entry is; some file systems refuse to open a
    # directory for this, and then the rename is as durable as they make it.
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path: str | os.PathLike, write: Callable[[BinaryIO], object]) -> Path:
    """Call write(fh) on a temporary file beside path, then make it path atomically; returns path.

    The file gets the usual permissions (0666 less the umask). If write raises, nothing is left
    behind and an existing file at path is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".tmp-{path.stem}-{os.getpid()}-{uuid.uuid4().hex[:8]}{path.suffix}"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """atomic_write of UTF-8 text."""
    data = text.encode("utf-8")
    return atomic_write(path, lambda fh: fh.write(data))


__all__ = ["atomic_write", "atomic_write_text"]
