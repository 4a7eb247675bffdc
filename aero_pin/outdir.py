"""Output folders written as a unit: check, lock, write aside, swap in, manifest last.

Every command that writes a folder (``--out DIR``) goes through :class:`OutputFolder`:

1. **check** the path before any computation: not empty, not a file, not the current folder
   (or one that holds it), a name the file system allows, a parent that exists or can be
   made; an existing folder must be empty or an earlier aero-pin output (it has a
   ``manifest.json`` and only the files that manifest lists), so nothing a user put there is
   ever deleted;
2. **lock** it: an exclusive ``fcntl.flock`` on ``.DIR.lock`` beside it; a second command on
   the same folder is refused at once, naming the process that holds it;
3. the command writes into a fresh **temporary sibling** ``.DIR.tmp-<run id>``;
4. on success the **manifest** (every file with its size and SHA-256, the run's id, the
   command line, ``complete``) is written last, then the old folder is renamed aside, the new
   one renamed into place and the old one deleted. A run the command keeps although it is
   incomplete (a diverged simulation) is swapped in the same way with ``complete: false``.
   On failure or interrupt the temporary folder is deleted and the previous output stays as
   it was (or there is none).

Leftovers of a process killed outright (SIGKILL) are hidden siblings ``.DIR.lock`` and
``.DIR.tmp-*`` (or, killed between the two renames, ``.DIR.old-*``); the next command on the
same folder deletes them under the lock (an ``.old-*`` folder with no ``DIR`` beside it is
renamed back first: it is the previous output).
"""

from __future__ import annotations

import datetime
import errno
import fcntl
import hashlib
import json
import os
import shutil
import sys
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import TextIO

from aero_pin import __version__
from aero_pin.exceptions import FileAccessError, OutputFolderBusy, OutputFolderError

MANIFEST = "manifest.json"
MANIFEST_FORMAT = "aero_pin.output/1"
TAG_MAX = 120
"""Longest folder name used as is in the names of the lock and the temporary folder; a longer
one is shortened and hashed so that the hidden names still fit the file system."""


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def _path_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_PATH_MAX")
    except (OSError, ValueError):
        return 4096


def os_error_message(exc: OSError, action: str = "") -> str:
    """One line for an OS error: ``PATH: cannot ACTION: strerror``."""
    where = f"{exc.filename}: " if exc.filename is not None else ""
    what = f"cannot {action}: " if action else ""
    reason = exc.strerror or str(exc)
    return f"{where}{what}{reason}"


def _access_error(exc: OSError, display: str, action: str) -> FileAccessError:
    reason = exc.strerror or str(exc)
    return FileAccessError(
        f"--out {display}: cannot {action}: {reason}", exc.errno, str(exc.filename or display)
    )


def _existing_ancestor(path: Path) -> Path:
    for candidate in (path, *path.parents):
        try:
            if candidate.exists():
                return candidate
        except OSError:  # a component too long: look further up
            continue
    return Path("/")


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
        os.fsync(fh.fileno())
    return digest.hexdigest()


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def read_manifest(folder: str | Path) -> dict | None:
    """The manifest of an aero-pin output folder, or None when it has none (or not one of
    ours)."""
    path = Path(folder) / MANIFEST
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not (isinstance(doc, dict) and doc.get("format") == MANIFEST_FORMAT):
        return None
    if not isinstance(doc.get("files"), list):
        return None
    return doc


def verify_folder(folder: str | Path) -> dict:
    """The manifest of an aero-pin output folder, checked against the folder: every file it
    lists is there with its size and SHA-256, and no other file is.

    Raises:
        OutputFolderError: no manifest, or the folder does not match it (naming the file).
    """
    folder = Path(folder)
    manifest = read_manifest(folder)
    if manifest is None:
        raise OutputFolderError(f"{folder} has no aero-pin {MANIFEST}")
    listed = {entry["path"]: entry for entry in manifest["files"]}
    unlisted = sorted(set(_listed_files(folder)) - {MANIFEST} - set(listed))
    if unlisted:
        raise OutputFolderError(f"{folder}: {unlisted[0]} is not in its {MANIFEST}")
    for name, entry in listed.items():
        path = folder / name
        if not path.is_file():
            raise OutputFolderError(f"{folder}: {name} is in its {MANIFEST} but missing")
        if path.stat().st_size != entry["bytes"] or _sha256(path) != entry["sha256"]:
            raise OutputFolderError(f"{folder}: {name} differs from its {MANIFEST} entry")
    return manifest


def _listed_files(folder: Path) -> list[str]:
    """Every file under ``folder`` as a POSIX path relative to it (folders are not listed)."""
    out = []
    for root, dirs, files in os.walk(folder):
        dirs.sort()
        for name in sorted(files):
            out.append((Path(root) / name).relative_to(folder).as_posix())
    return out


def _foreign_files(folder: Path) -> list[str]:
    """Files of an existing folder that no aero-pin manifest there lists (all of them when
    it has no manifest)."""
    present = _listed_files(folder)
    if not present:
        return []
    manifest = read_manifest(folder)
    if manifest is None:
        return present
    listed = {entry.get("path") for entry in manifest["files"] if isinstance(entry, dict)}
    listed.add(MANIFEST)
    return [name for name in present if name not in listed]


class OutputFolder:
    """One command's output folder, as a transaction (see the module docstring).

    Use :meth:`open` (checks and locks), write into :attr:`work`, then :meth:`commit` or
    :meth:`abort`. ``display`` is the path as the user gave it (for messages).
    """

    def __init__(self, display: str, target: Path, work: Path, lock_fd: int, lock_path: Path):
        self.display = display
        self.target = target
        self.work = work
        self.run_id = work.name.rsplit("-", 1)[-1]
        self._lock_fd: int | None = lock_fd
        self._lock_path = lock_path
        self.existed = target.exists()

    # --- opening -----------------------------------------------------------------------

    @classmethod
    def open(cls, out: str | os.PathLike[str]) -> OutputFolder:
        """Check ``out``, lock it, clear stale leftovers and make the temporary folder.

        Raises:
            OutputFolderError: the path cannot be an output folder (why, in one line).
            OutputFolderBusy: another command holds it.
            FileAccessError: the file system refuses (read-only, permission, full, ...).
        """
        display = os.fspath(out)
        if display == "":
            raise OutputFolderError(
                "--out '' is an empty path; give the folder to write, e.g. --out runs/exp1"
            )
        given = Path(display)
        target = Path(os.path.realpath(given))
        name = target.name
        if name in ("", ".", ".."):
            raise OutputFolderError(f"--out {display}: the root folder cannot be an output folder")
        parent = target.parent
        ancestor = _existing_ancestor(parent)
        if not ancestor.is_dir():
            raise OutputFolderError(
                f"--out {display}: {ancestor} is a file, so no folder can be made inside it"
            )
        limit = _name_max(ancestor)
        size = len(os.fsencode(name))
        if size > limit:
            raise OutputFolderError(
                f"--out {display[:40]}...: the folder name is {size} bytes long; this file "
                f"system allows at most {limit}",
                errno.ENAMETOOLONG,
            )
        path_limit = _path_max(ancestor)
        longest = len(os.fsencode(str(target))) + 60  # room for the files written inside
        if longest > path_limit:
            raise OutputFolderError(
                f"--out {display[:40]}...: the path is {len(os.fsencode(str(target)))} bytes "
                f"long; this file system allows paths of at most {path_limit} bytes, files "
                "inside included",
                errno.ENAMETOOLONG,
            )
        cwd = Path(os.path.realpath(os.getcwd()))
        if target == cwd or target in cwd.parents:
            raise OutputFolderError(
                f"--out {display} is the current folder or holds it; give a folder of its own "
                "(e.g. --out out)"
            )
        if target.exists() and not target.is_dir():
            raise OutputFolderError(
                f"--out {display} exists and is not a folder; give a folder path (a new or an "
                "empty folder, or an earlier aero-pin output)"
            )
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise _access_error(exc, display, f"create its parent folder {parent}") from None
        tag = name
        if len(os.fsencode(tag)) > TAG_MAX:
            tag = name[: TAG_MAX // 4] + "-" + hashlib.sha256(os.fsencode(name)).hexdigest()[:16]
        lock_path = parent / f".{tag}.lock"
        lock_fd = _lock(lock_path, display)
        try:
            for stale in parent.glob(f".{_glob_escape(tag)}.tmp-*"):
                shutil.rmtree(stale, ignore_errors=True)
            for stale in sorted(parent.glob(f".{_glob_escape(tag)}.old-*")):
                if not target.exists():  # killed between the two renames: put it back
                    os.rename(stale, target)
                else:
                    shutil.rmtree(stale, ignore_errors=True)
            if target.is_dir():
                foreign = _foreign_files(target)
                if foreign:
                    shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
                    if read_manifest(target) is None:
                        why = (
                            f"is not an aero-pin output folder (it holds {shown} and no {MANIFEST})"
                        )
                    else:
                        why = f"holds files its {MANIFEST} does not list ({shown})"
                    raise OutputFolderError(
                        f"--out {display} {why}; aero-pin replaces the whole folder, so give "
                        "a new or empty folder, or move those files away"
                    )
                _probe_writable(target, display)
            work = parent / f".{tag}.tmp-{uuid.uuid4().hex[:12]}"
            try:
                os.mkdir(work, 0o777)
            except OSError as exc:
                raise _access_error(exc, display, "create a folder beside it") from None
            return cls(display, target, work, lock_fd, lock_path)
        except BaseException:
            _unlock(lock_fd, lock_path)
            raise

    # --- writing -----------------------------------------------------------------------

    @property
    def closed(self) -> bool:
        """True once committed or aborted."""
        return self._lock_fd is None

    def work_for_command(self) -> Path:
        """The temporary folder as the command should see it: relative when ``--out`` was."""
        given = Path(self.display)
        if not given.is_absolute() and Path(os.path.realpath(given.parent)) == self.target.parent:
            return given.parent / self.work.name
        return self.work

    def manifest(self, complete: bool, exit_code: int, command_line: Sequence[str]) -> dict:
        """The manifest of what :attr:`work` holds now."""
        files = [
            {
                "path": name,
                "bytes": (self.work / name).stat().st_size,
                "sha256": _sha256(self.work / name),
            }
            for name in _listed_files(self.work)
            if name != MANIFEST
        ]
        return {
            "format": MANIFEST_FORMAT,
            "run_id": self.run_id,
            "complete": bool(complete),
            "exit_status": int(exit_code),
            "command": list(command_line),
            "aero_pin_version": __version__,
            "written_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "files": files,
        }

    def commit(self, complete: bool, exit_code: int, command_line: Sequence[str]) -> None:
        """Write the manifest last, then swap the folder into place and release the lock.

        Raises:
            FileAccessError: the manifest cannot be written or the folder not moved (the
                previous output is then left in place).
        """
        try:
            doc = self.manifest(complete, exit_code, command_line)
            text = json.dumps(doc, indent=2) + "\n"
            tmp = self.work / f".{MANIFEST}.tmp"
            with tmp.open("w", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, self.work / MANIFEST)
            _fsync_dir(self.work)
            old = None
            if self.target.exists():
                old = self.work.with_name(self.work.name.replace(".tmp-", ".old-"))
                os.rename(self.target, old)
            try:
                os.rename(self.work, self.target)
            except OSError:
                if old is not None:
                    os.rename(old, self.target)
                raise
            _fsync_dir(self.target.parent)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        except OSError as exc:
            self.abort()
            raise _access_error(exc, self.display, "write the output folder") from None
        self._release()

    def abort(self) -> None:
        """Delete the temporary folder and release the lock (the previous output stays)."""
        if self.closed:
            return
        shutil.rmtree(self.work, ignore_errors=True)
        self._release()

    def abort_state(self) -> str:
        """Abort, and say what the failed or interrupted run leaves, in words."""
        self.abort()
        if self.existed and self.target.is_dir() and any(self.target.iterdir()):
            return f"{self.display} left as it was"
        return f"nothing written to {self.display}"

    def _release(self) -> None:
        if self._lock_fd is not None:
            _unlock(self._lock_fd, self._lock_path)
            self._lock_fd = None

    # --- messages ----------------------------------------------------------------------

    @contextmanager
    def streams_name_the_target(self) -> Iterator[None]:
        """While the command runs, its messages name ``--out`` as given, not the temporary
        folder it writes into (the folder will be there under that name when it succeeds)."""
        replace = {
            str(self.work_for_command()): self.display.rstrip("/") or self.display,
            str(self.work): str(self.target),
        }
        saved = sys.stdout, sys.stderr
        sys.stdout, sys.stderr = (_Renaming(s, replace) for s in saved)
        try:
            yield
        finally:
            sys.stdout, sys.stderr = saved


class _Renaming:
    """A text stream that rewrites some strings on the way through."""

    def __init__(self, stream: TextIO, replace: dict[str, str]) -> None:
        self._stream = stream
        self._replace = sorted(replace.items(), key=lambda kv: -len(kv[0]))

    def write(self, text: str) -> int:
        for old, new in self._replace:
            text = text.replace(old, new)
        return self._stream.write(text)

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def _glob_escape(text: str) -> str:
    return "".join(f"[{c}]" if c in "*?[" else c for c in text)


def _probe_writable(folder: Path, display: str) -> None:
    """Refuse an existing folder that cannot be replaced (not writable, a read-only mount)."""
    if not os.access(folder, os.W_OK):
        reason = "it is on a read-only file system" if _read_only(folder) else "not writable"
        raise FileAccessError(
            f"--out {display}: cannot replace the folder: {reason}",
            errno.EROFS if _read_only(folder) else errno.EACCES,
            str(folder),
        )


def _read_only(folder: Path) -> bool:
    try:
        return bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
    except OSError:
        return False


def _lock(lock_path: Path, display: str) -> int:
    """An exclusive lock on ``lock_path`` (created), refused at once if another holds it."""
    while True:
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise _access_error(exc, display, "create its lock file beside it") from None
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
            raise _access_error(exc, display, "lock it") from None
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


def _unlock(fd: int, lock_path: Path) -> None:
    with suppress(OSError):
        lock_path.unlink(missing_ok=True)
    os.close(fd)
