"""The exclusive lock of an output folder: one aero-pin command writes a folder at a time.

An ``fcntl.flock`` on a lock file (``.DIR.lock`` beside an output folder, ``.sweep.lock`` in a
sweep folder), taken at once or refused, naming the process that holds it (its pid is written
into the file). The file is removed when the lock is released.
"""

from __future__ import annotations

import errno
import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

from aero_pin.exceptions import FileAccessError, OutputFolderBusy


def access_error(exc: OSError, display: str, action: str) -> FileAccessError:
    """The one-line error of an OS error on ``--out DISPLAY``: ``cannot ACTION: reason``."""
    reason = exc.strerror or str(exc)
    return FileAccessError(
        f"--out {display}: cannot {action}: {reason}", exc.errno, str(exc.filename or display)
    )


def lock_file(lock_path: Path, display: str) -> int:
    """An exclusive lock on ``lock_path`` (created), refused at once if another holds it."""
    while True:
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise access_error(exc, display, "create its lock file beside it") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
            except OSError:
                holder = ""
            os.close(fd)
            who = f" (pid {holder})" if holder.isdigit() else ""
            raise OutputFolderBusy(
                f"--out {display} is being written by another aero-pin command{who}; wait for "
                "it to finish or choose another folder",
                errno.EBUSY,
                str(lock_path),
            ) from None
        except OSError as exc:
            os.close(fd)
            raise access_error(exc, display, "lock it") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(lock_path).st_ino
        except FileNotFoundError:
            same = False
        if not same:  # the holder removed the file as we opened it: try again
            os.close(fd)
            continue
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        except OSError:
            pass  # the pid is only for the message of a refused second command
        return fd


@contextmanager
def folder_lock(lock_path: Path, display: str) -> Iterator[None]:
    """Hold the exclusive lock ``lock_path`` (made, and removed when released) while the
    block runs; a second holder is refused at once, naming the first one's pid.

    Raises:
        OutputFolderBusy: another process holds it.
        FileAccessError: the lock file cannot be made.
    """
    fd = lock_file(lock_path, display)
    try:
        yield
    finally:
        unlock_file(fd, lock_path)


def unlock_file(fd: int, lock_path: Path) -> None:
    with suppress(OSError):
        lock_path.unlink(missing_ok=True)
    os.close(fd)
