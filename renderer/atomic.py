"""Atomic file writes: a reader sees the old file or the new one, never half of one.

Takes a destination path (and bytes, or a block of code that writes a temp
file). Hands on nothing but the finished file: data goes to a temp file in the
destination's own directory (so the final rename never crosses a filesystem),
which is flushed and renamed over the destination with os.replace on success,
and removed on any failure. Temp names carry the writer's pid
(`.NAME.renderer-HOST-PID-XXXX.tmp.png`, see renderer/tempfiles.py): the first write
into a folder removes the temp files of writers that were killed.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from . import tempfiles


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temp path beside `path`; rename it into place if the block succeeds.

    The temp name keeps the destination's suffix, so writers that pick a
    format from the extension (Pillow, numpy) still do the right thing. The
    parent directory must exist. If the block raises, or writes nothing at
    the temp path, the destination is left untouched.
    """
    dest = Path(path)
    parent = dest.parent if str(dest.parent) else Path(".")
    # Created by hand rather than with mkstemp: mode 0666 filtered by the umask
    # gives the file the permissions a plain open() would (mkstemp makes 0600).
    tempfiles.sweep(parent, tempfiles.OUTPUT_TEMP)
    while True:
        tmp = parent / f".{dest.name}.{tempfiles.tag()}.tmp{dest.suffix}"
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            break
        except FileExistsError:
            continue
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"{tmp}: nothing was written to the temporary file")
        os.replace(tmp, dest)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_synced(tmp: Path, data: bytes) -> None:
    """`data` into the temporary `tmp`, flushed to disk: what an atomic write renames into place."""
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write `data` to `path` atomically (flushed to disk before the rename)."""
    with atomic_path(path) as tmp:
        write_synced(tmp, data)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write `text` as UTF-8 to `path` atomically."""
    write_bytes_atomic(path, text.encode("utf-8"))
