"""An aero-pin output folder's ``manifest.json``: read it, check a folder against it, and say
why a folder may not be replaced.

The manifest lists every file of the folder with its size and SHA-256 (written last, by
:class:`aero_pin.outdir.OutputFolder`). A folder matches it when every listed file is there,
a regular file of that size and hash, and no other file is (a link counts as a file).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from aero_pin.exceptions import OutputFolderError
from aero_pin.io import load_json

MANIFEST = "manifest.json"
MANIFEST_FORMAT = "aero_pin.output/1"


def sha256_file(path: Path) -> str:
    """SHA-256 (hex) of a file's bytes, read in blocks (and synced to disk)."""
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
        os.fsync(fh.fileno())
    return digest.hexdigest()


def read_manifest(folder: str | Path) -> dict | None:
    """The manifest of an aero-pin output folder, or None when it has none (or not one of
    ours)."""
    path = Path(folder) / MANIFEST
    if path.is_symlink():
        return None
    try:
        doc = load_json(path.read_text(encoding="utf-8"), str(path), MANIFEST)
    except (OSError, ValueError):  # unreadable, not UTF-8, malformed, NaN, nested too deep
        return None
    if not (isinstance(doc, dict) and doc.get("format") == MANIFEST_FORMAT):
        return None
    if not isinstance(doc.get("files"), list):
        return None
    return doc


def _entry_path(entry: object) -> str | None:
    """The path of a manifest entry ``{path, bytes, sha256}`` whose path stays inside the
    folder, else None."""
    if not isinstance(entry, dict):
        return None
    name = entry.get("path")
    if not (
        isinstance(name, str)
        and isinstance(entry.get("bytes"), int)
        and isinstance(entry.get("sha256"), str)
        and name not in ("", MANIFEST)
        and not Path(name).is_absolute()
        and ".." not in Path(name).parts
    ):
        return None
    return name


def _manifest_entries(folder: Path, manifest: dict) -> dict[str, dict]:
    """The manifest's files by path, each checked to be a plain entry inside the folder.

    Raises:
        OutputFolderError: an entry that is not ``{path, bytes, sha256}`` or whose path
            leaves the folder.
    """
    listed: dict[str, dict] = {}
    for entry in manifest["files"]:
        name = _entry_path(entry)
        if name is None:
            raise OutputFolderError(f"{folder}: its {MANIFEST} has a malformed entry {entry!r}")
        listed[name] = entry
    return listed


def verify_folder(folder: str | Path) -> dict:
    """The manifest of an aero-pin output folder, checked against the folder: every file it
    lists is there (a regular file, not a link) with its size and SHA-256, and no other file
    is.

    Raises:
        OutputFolderError: no manifest, or the folder does not match it (naming the file).
    """
    folder = Path(folder)
    manifest = read_manifest(folder)
    if manifest is None:
        raise OutputFolderError(f"{folder} has no aero-pin {MANIFEST}")
    listed = _manifest_entries(folder, manifest)
    unlisted = sorted(set(listed_files(folder)) - {MANIFEST} - set(listed))
    if unlisted:
        raise OutputFolderError(f"{folder}: {unlisted[0]} is not in its {MANIFEST}")
    for name, entry in listed.items():
        path = folder / name
        if path.is_symlink() or not path.is_file():
            raise OutputFolderError(f"{folder}: {name} is in its {MANIFEST} but missing")
        if path.stat().st_size != entry["bytes"] or sha256_file(path) != entry["sha256"]:
            raise OutputFolderError(f"{folder}: {name} differs from its {MANIFEST} entry")
    return manifest


def listed_files(folder: Path) -> list[str]:
    """Every file under ``folder`` as a POSIX path relative to it (folders are not listed;
    a symbolic link is, as a file, wherever it points)."""
    out = []
    for root, dirs, files in os.walk(folder):
        links = [name for name in dirs if os.path.islink(os.path.join(root, name))]
        dirs[:] = sorted(name for name in dirs if name not in links)
        for name in sorted([*files, *links]):
            out.append((Path(root) / name).relative_to(folder).as_posix())
    return out


def refusal(folder: Path, display: str) -> str | None:
    """Why ``folder`` (an existing folder or link) may not be replaced without ``--force``,
    or None when it is a complete aero-pin output that matches its manifest."""
    if folder.is_symlink():
        return (
            f"is a symbolic link (to {os.readlink(folder)}); aero-pin replaces the folder it is "
            "given, so give a real folder"
        )
    present = listed_files(folder)
    if not present and not any(folder.iterdir()):
        return "is an empty folder aero-pin did not write; give a new folder or remove it"
    if read_manifest(folder) is None:
        shown = ", ".join(present[:3]) + (", ..." if len(present) > 3 else "")
        holds = f"it holds {shown} and " if present else "it holds only folders and "
        return (
            f"is not an aero-pin output folder ({holds}no {MANIFEST}); aero-pin replaces the "
            "whole folder, so give a new folder or move those files away"
        )
    try:
        verify_folder(folder)
    except OutputFolderError as exc:
        what = str(exc).removeprefix(f"{folder}: ").removeprefix(str(folder))
        return (
            f"no longer matches its {MANIFEST} ({what.strip()}); aero-pin replaces only "
            "its own unchanged output, so give a new folder or move your files away"
        )
    return None
