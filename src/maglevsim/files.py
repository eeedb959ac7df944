"""Writing files so that an interruption never leaves a truncated one behind."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

__all__ = ["atomic_write", "atomic_path"]


def _named(exc: OSError, path: Path) -> OSError:
    """``exc`` as an OSError of the same kind (errno) naming ``path``, not the temporary file
    (a failed ``write`` or ``fsync`` names no file at all)."""
    if exc.filename == str(path) and exc.filename2 is None:
        return exc
    if exc.errno is None:
        return OSError(None, str(exc), str(path))
    return OSError(exc.errno, exc.strerror, str(path))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it is renamed over ``path``.

    For writers that want a file name (netCDF, figures). ``os.replace`` is atomic on POSIX, so
    readers see either the old file or the whole new one; on any error the temporary file is
    removed and ``path`` is untouched. An :class:`OSError` (disk full, no permission) is
    raised as an OSError of the same errno whose ``filename`` is ``path``.
    """
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise _named(exc, path) from exc
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise _named(exc, path) from exc
        raise


def atomic_write(path: str | os.PathLike,
                 data: bytes | str | Callable[[IO[bytes]], None]) -> Path:
    """Write ``data`` (bytes, UTF-8 text, or a function writing into a binary file) atomically.

    The content is flushed and synced before the rename (:func:`atomic_path`).
    """
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        if callable(data):
            data(fh)
        else:
            fh.write(data.encode("utf-8") if isinstance(data, str) else data)
        fh.flush()
        os.fsync(fh.fileno())
    return Path(path)

