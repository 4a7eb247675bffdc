"""Output folders written as a unit: check, lock, write aside, swap in, manifest last.

Every command that writes a folder (``--out DIR``) goes through :class:`OutputFolder`, which
owns only what aero-pin made:

1. **check** the path before any computation: not empty, not a file, not the current folder
   (or one that holds it), a name the file system allows. An existing ``DIR`` is replaced
   only when it is a complete aero-pin output that still matches its ``manifest.json``
   (every file it lists there with its size and SHA-256, and no other file); an empty
   folder, a symbolic link, a folder without a manifest or one whose files were edited,
   added or removed is refused, naming it, unless ``force`` (``--force``: the name given is
   replaced; a symbolic link is replaced as a link, what it points to is left alone);
2. **lock** it: an exclusive ``fcntl.flock`` on ``.DIR.lock`` beside it; a second command on
   the same folder is refused at once, naming the process that holds it;
3. the command writes into a fresh **temporary sibling** ``.DIR.tmp-<12 hex digits>`` that
   holds a marker file (:data:`WORK_MARKER`, naming ``DIR`` and the run id);
4. on success the **manifest** (every file with its size and SHA-256, the run's id, the
   command line, ``complete``) is written last, the marker removed, the old folder renamed
   aside to ``.DIR.old-<run id>`` (given a marker), the new one renamed into place and the
   old one deleted. A run the command keeps although it is incomplete (a diverged
   simulation) is swapped in the same way with ``complete: false``. On failure or interrupt
   the temporary folder is deleted and the previous output stays as it was (or there is
   none): a refused run changes nothing on disk (parent folders it made are removed again).

Leftovers of a process killed outright (SIGKILL) are hidden siblings ``.DIR.lock`` and
``.DIR.tmp-*`` (or, killed between the two renames, ``.DIR.old-*``). Only a sibling whose
name is exactly ``.DIR.tmp-`` / ``.DIR.old-`` and 12 hex digits and that holds a marker
naming ``DIR`` and that id is aero-pin's: the next successful command on the same folder
deletes those, under the lock (an ``.old-*`` folder with no ``DIR`` beside it is renamed back
first, when the folder is opened: it is the previous output). Nothing else is deleted.

The manifest and the check of a folder against it are :mod:`aero_pin.manifest`; the lock is
:mod:`aero_pin.folder_lock`.
"""

from __future__ import annotations

import datetime
import errno
import hashlib
import json
import os
import re
import shutil
import sys
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TextIO

from aero_pin import __version__
from aero_pin.exceptions import FileAccessError, OutputFolderError
from aero_pin.folder_lock import access_error, folder_lock, lock_file, unlock_file
from aero_pin.manifest import (
    MANIFEST,
    MANIFEST_FORMAT,
    listed_files,
    read_manifest,
    refusal,
    sha256_file,
    verify_folder,
)

WORK_MARKER = ".aero-pin-work.json"
"""The marker file in a temporary or old folder: what makes it aero-pin's to delete."""
WORK_FORMAT = "aero_pin.work/1"
RUN_ID_HEX = 12
"""Hex digits of a run id (the random suffix of the hidden folders)."""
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


def _existing_ancestor(path: Path) -> Path:
    for candidate in (path, *path.parents):
        try:
            if candidate.exists():
                return candidate
        except OSError:  # a component too long: look further up
            continue
    return Path("/")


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


class OutputFolder:
    """One command's output folder, as a transaction (see the module docstring).

    Use :meth:`open` (checks and locks), write into :attr:`work`, then :meth:`commit` or
    :meth:`abort`. ``display`` is the path as the user gave it (for messages).
    """

    def __init__(
        self,
        display: str,
        target: Path,
        work: Path,
        lock_fd: int,
        lock_path: Path,
        made_parents: Sequence[Path] = (),
    ):
        self.display = display
        self.target = target
        self.work = work
        self.run_id = work.name.rsplit("-", 1)[-1]
        self._lock_fd: int | None = lock_fd
        self._lock_path = lock_path
        self._made_parents = tuple(made_parents)
        self.existed = os.path.lexists(target)

    # --- opening -----------------------------------------------------------------------

    @classmethod
    def open(cls, out: str | os.PathLike[str], force: bool = False) -> OutputFolder:
        """Check ``out``, lock it, put back a previous output a killed run left aside, and
        make the temporary folder.

        Args:
            out: the folder, as the user gave it.
            force: replace an existing folder (or link) that is not an unchanged aero-pin
                output (``--force``).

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
        if given.name in ("", ".", ".."):
            target = Path(os.path.realpath(given))
        else:  # the last name as given: a symbolic link is not followed
            target = Path(os.path.realpath(given.parent)) / given.name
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
        if target.exists() and not target.is_dir() and not target.is_symlink():
            raise OutputFolderError(
                f"--out {display} exists and is not a folder; give a folder path (a new folder, "
                "or an earlier aero-pin output)"
            )
        made = _missing_folders(parent)
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            _remove_made(made)
            raise access_error(exc, display, f"create its parent folder {parent}") from None
        tag = name
        if len(os.fsencode(tag)) > TAG_MAX:
            tag = name[: TAG_MAX // 4] + "-" + hashlib.sha256(os.fsencode(name)).hexdigest()[:16]
        lock_path = parent / f".{tag}.lock"
        try:
            lock_fd = lock_file(lock_path, display)
        except BaseException:
            _remove_made(made)
            raise
        try:
            if not os.path.lexists(target):  # killed between the two renames: put it back
                for stale in _leftovers(parent, tag, name, "old"):
                    (stale / WORK_MARKER).unlink(missing_ok=True)
                    os.rename(stale, target)
                    break
            if os.path.lexists(target) and not force:
                why = refusal(target, display)
                if why is not None:
                    raise OutputFolderError(
                        f"--out {display} {why} (or pass --force to replace it)"
                    )
            if target.is_dir() and not target.is_symlink():
                _probe_writable(target, display)
            work = parent / f".{tag}.tmp-{uuid.uuid4().hex[:RUN_ID_HEX]}"
            try:
                os.mkdir(work, 0o777)
                _write_marker(work, name)
            except OSError as exc:
                shutil.rmtree(work, ignore_errors=True)
                raise access_error(exc, display, "create a folder beside it") from None
            return cls(display, target, work, lock_fd, lock_path, made)
        except BaseException:
            unlock_file(lock_fd, lock_path)
            _remove_made(made)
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
        """The manifest of what :attr:`work` holds now (its marker aside)."""
        files = [
            {
                "path": name,
                "bytes": (self.work / name).stat().st_size,
                "sha256": sha256_file(self.work / name),
            }
            for name in listed_files(self.work)
            if name not in (MANIFEST, WORK_MARKER)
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
        """Write the manifest last, then swap the folder into place, delete the leftovers of
        killed runs on this folder (only aero-pin's: module docstring) and release the lock.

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
            (self.work / WORK_MARKER).unlink(missing_ok=True)
            _fsync_dir(self.work)
            old = None
            if os.path.lexists(self.target):
                old = self.work.with_name(self.work.name.replace(".tmp-", ".old-"))
                os.rename(self.target, old)
                if not old.is_symlink():
                    _write_marker(old, self.target.name)
            try:
                os.rename(self.work, self.target)
            except OSError:
                if old is not None:
                    (old / WORK_MARKER).unlink(missing_ok=True)
                    os.rename(old, self.target)
                raise
            _fsync_dir(self.target.parent)
            if old is not None:
                _delete_leftover(old)
            tag = self.work.name[1:].rsplit(".tmp-", 1)[0]
            for kind in ("tmp", "old"):
                for stale in _leftovers(self.target.parent, tag, self.target.name, kind):
                    _delete_leftover(stale)
        except OSError as exc:
            self.abort()
            raise access_error(exc, self.display, "write the output folder") from None
        self._release()

    def abort(self) -> None:
        """Delete the temporary folder, the parent folders this run made (when empty) and
        release the lock (the previous output stays)."""
        if self.closed:
            return
        shutil.rmtree(self.work, ignore_errors=True)
        self._release()
        _remove_made(self._made_parents)

    def abort_state(self) -> str:
        """Abort, and say what the failed or interrupted run leaves, in words."""
        self.abort()
        if self.existed and os.path.lexists(self.target):
            return f"{self.display} left as it was"
        return f"nothing written to {self.display}"

    def _release(self) -> None:
        if self._lock_fd is not None:
            unlock_file(self._lock_fd, self._lock_path)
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


def _write_marker(folder: Path, output_name: str) -> None:
    """Mark ``folder`` (a temporary or old folder) as aero-pin's, for ``output_name``."""
    run_id = folder.name.rsplit("-", 1)[-1]
    doc = {"format": WORK_FORMAT, "output": output_name, "run_id": run_id, "pid": os.getpid()}
    (folder / WORK_MARKER).write_text(json.dumps(doc) + "\n", encoding="utf-8")


def _leftovers(parent: Path, tag: str, output_name: str, kind: str) -> list[Path]:
    """The ``.TAG.KIND-<id>`` siblings that are aero-pin's: the exact name, and a marker
    naming ``output_name`` and that id (an old folder that is a link is recognised by its
    name: deleting it deletes the link only)."""
    pattern = re.compile(re.escape(f".{tag}.{kind}-") + f"([0-9a-f]{{{RUN_ID_HEX}}})")
    found = []
    try:
        names = sorted(os.listdir(parent))
    except OSError:
        return []
    for entry in names:
        match = pattern.fullmatch(entry)
        if match is None:
            continue
        path = parent / entry
        if kind == "old" and path.is_symlink():
            found.append(path)
            continue
        if path.is_symlink() or not path.is_dir():
            continue
        try:
            doc = json.loads((path / WORK_MARKER).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if (
            isinstance(doc, dict)
            and doc.get("format") == WORK_FORMAT
            and doc.get("output") == output_name
            and doc.get("run_id") == match.group(1)
        ):
            found.append(path)
    return found


def _delete_leftover(path: Path) -> None:
    """Delete a temporary or old folder of ours (a link: the link, never what it names)."""
    if path.is_symlink():
        path.unlink(missing_ok=True)
    else:
        shutil.rmtree(path, ignore_errors=True)


def _missing_folders(folder: Path) -> list[Path]:
    """``folder`` and its ancestors that do not exist yet, deepest first."""
    missing = []
    for candidate in (folder, *folder.parents):
        try:
            if candidate.exists():
                break
        except OSError:
            pass
        missing.append(candidate)
    return missing


def _remove_made(folders: Sequence[Path]) -> None:
    """Remove the folders a run made (deepest first), each only while it is empty."""
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            return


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


__all__ = [
    "MANIFEST",
    "MANIFEST_FORMAT",
    "OutputFolder",
    "folder_lock",
    "os_error_message",
    "read_manifest",
    "verify_folder",
]
