"""Atomic writes: a file is written to a hidden temporary name in its
destination directory, flushed, fsync'ed and renamed into place with
``os.replace``, so an interrupted write never leaves a file that looks whole."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

# ---------------------------------------------------------------------------
# Atomic writes
# ---------------------------------------------------------------------------


def _fsync_dir(directory: Path) -> None:
    """Make a rename durable (best effort: not every platform can open a directory)."""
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


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Context manager giving a temporary path that becomes ``path`` on success.

    The temporary file lives in the destination directory under a hidden name
    (``.<name>.<random>.tmp<suffix>``, so globs such as ``snapshot_*.hdf5`` never
    see it, and tools that pick a format from the suffix still can).  On a
    clean exit it is fsync'ed and renamed onto ``path`` with ``os.replace``; on
    any exception (KeyboardInterrupt included) it is removed and ``path`` is
    left as it was.

    Parameters
    ----------
    path : str or os.PathLike
        Final destination; its directory must exist.

    Yields
    ------
    pathlib.Path
        The temporary path to write to (it exists, empty, when yielded).
    """
    final = Path(path)
    directory = final.parent
    fd, tmp_name = tempfile.mkstemp(
        dir=directory, prefix=f".{final.name}.", suffix=f".tmp{final.suffix}"
    )
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        # mkstemp creates 0600; give the file the mode a plain open() would.
        try:
            mode = final.stat().st_mode & 0o777
        except FileNotFoundError:
            mode = 0o644
        os.chmod(tmp, mode)
        os.replace(tmp, final)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    _fsync_dir(directory)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, ``os.replace``).

    Parameters
    ----------
    path : str or os.PathLike
        Destination file.
    data : bytes
        Content.
    """
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8, newlines untranslated) to ``path`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file.
    text : str
        Content.
    """
    atomic_write_bytes(path, text.encode("utf-8"))


