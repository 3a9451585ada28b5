"""How a run writes its files: each one complete or absent, whatever kills the run.

Every output is written under a temporary name in its own directory
(.frame_00003.tmp.png for frame_00003.png) and renamed over the real name
when complete (os.replace is atomic on POSIX), so a killed run leaves each
file whole or not there. A run removes the temporaries a killed run left
(remove_temporaries). A write that fails (a full disk) removes its temporary
and raises WriteFailed naming the real file.

The run directory is locked (fcntl.flock on .sphpy.lock) while a run
writes there: a second run into it is refused (RunDirectoryBusy).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import re
from collections.abc import Iterator
from pathlib import Path

#: The lock file in a run directory (empty; the lock is the kernel's, gone with the process).
LOCK_NAME = ".sphpy.lock"
_TEMPORARY = re.compile(r"^\..+\.tmp(\.[A-Za-z0-9]+)?$")


class WriteFailed(OSError):
    """An output file could not be written (its temporary is removed): filename is the file's path."""


class RunDirectoryBusy(ValueError):
    """Another run holds the lock on the output directory."""


def temporary(path: Path) -> Path:
    """The name `path` is written under until complete: .stem.tmp.suffix beside it (the suffix
    kept, for writers that choose the format by it)."""
    return path.with_name(f".{path.stem}.tmp{path.suffix}")


def remove_temporaries(*directories: Path) -> None:
    """Remove the temporaries a killed run left in these directories (and the old state.npz.tmp.npz)."""
    for directory in directories:
        if not directory.is_dir():
            continue
        for entry in directory.iterdir():
            if (_TEMPORARY.match(entry.name) or entry.name.endswith(".npz.tmp.npz")) and entry.is_file():
                entry.unlink(missing_ok=True)


def failed(path: Path, err: BaseException) -> WriteFailed:
    """WriteFailed naming `path` (not its temporary) for the OSError `err`."""
    code = getattr(err, "errno", None) or errno.EIO
    why = getattr(err, "strerror", None) or str(err) or type(err).__name__
    return WriteFailed(code, why, str(path))


@contextlib.contextmanager
def replacing(path: Path, *, sync: bool = False) -> Iterator[Path]:
    """Yield the temporary to write `path`'s new content to; rename it over `path` when the block ends.

    sync: fsync the file and its directory first (for the state files a resume
    needs, so that they also survive a power cut). If the block raises, the
    temporary is removed and `path` is left as it was; an OSError becomes WriteFailed.
    """
    tmp = temporary(path)
    try:
        yield tmp
        if sync:
            _fsync(tmp)
        os.replace(tmp, path)
        if sync:
            _fsync(path.parent)
    except BaseException as err:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        if isinstance(err, OSError) and not isinstance(err, WriteFailed):
            raise failed(path, err) from err
        raise


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class DirectoryLock:
    """An exclusive flock on directory/.sphpy.lock, held until release() (or the process ends)."""

    def __init__(self, directory: Path):
        self.path = directory / LOCK_NAME
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(self._fd, 32, 0).decode(errors="replace").strip() or "?"
            os.close(self._fd)
            raise RunDirectoryBusy(
                f"--out = {str(directory)!r}: another sphpy run (pid {holder}) is writing there; "
                f"wait for it or choose another directory"
            ) from None
        os.ftruncate(self._fd, 0)
        os.pwrite(self._fd, f"{os.getpid()}\n".encode(), 0)

    def release(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)  # closing drops the flock
            self._fd = -1


def clear_numbered(directory: Path, stem: str, suffix: str, keep_below: int = 0) -> None:
    """Remove a previous run's numbered outputs (stem_NNNNN.suffix, nothing else) from keep_below on,
    so a shorter run leaves no stale frames and a resumed one keeps the earlier ones."""
    if directory.is_dir():
        pattern = re.compile(rf"^{re.escape(stem)}_(\d{{5,}})\.{re.escape(suffix)}$")
        for old in directory.iterdir():
            match = pattern.match(old.name)
            if match and int(match.group(1)) >= keep_below and old.is_file():
                old.unlink()


def numbered(directory: Path, stem: str, k: int, suffix: str) -> Path:
    """directory / f"{stem}_{k:05d}.{suffix}": frame k's file."""
    return directory / f"{stem}_{k:05d}.{suffix}"
