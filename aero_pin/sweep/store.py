"""The point store: ``DIR/points/<key>.json``, one file per finished point, written atomically.

A record is trusted only if it is this sweep's: valid JSON of :data:`POINT_FORMAT`, its key
the file's name and the expected point's, its values the point's, and its checksum (SHA-256
of the rest) intact. Anything else (a truncated or edited file, a file of another sweep or
another point) is never merged: the point is computed again and the file replaced.

The folder's ``sweep-spec.json`` names the sweep it holds (its digest: the kind, its options and
every point's key, in order); a different sweep in a used folder is refused. A sweep holds
the folder's lock (``DIR/.sweep.lock``, :meth:`PointStore.locked`) while it runs, so a second
sweep on the same folder is refused at once, naming the first one's process.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any

from aero_pin.exceptions import AeroPinError, ConfigError
from aero_pin.folder_lock import folder_lock
from aero_pin.io import atomic_write_text, load_json, read_text
from aero_pin.sweep.spec import canonical_json, digest

POINT_FORMAT = "aero_pin.sweep-point/1"
FOLDER_FORMAT = "aero_pin.sweep-folder/1"
MARKER = "sweep-spec.json"
"""The file that names the sweep a folder holds."""
LOCK = ".sweep.lock"
"""The lock file a running sweep holds inside its folder."""
_CHECKED = ("format", "key", "values", "status", "reason", "metrics")


def checksum(record: Mapping[str, Any]) -> str:
    """SHA-256 of the record's checked fields."""
    return digest({k: record.get(k) for k in _CHECKED})


class PointStore:
    """The points of one sweep folder.

    Args:
        folder: the sweep's output folder.
    """

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.points_dir = self.folder / "points"

    def locked(self) -> AbstractContextManager[None]:
        """The folder's lock, held while the block runs (the folder is made if need be).

        Raises:
            OutputFolderBusy: another sweep holds it (its pid named).
        """
        self.folder.mkdir(parents=True, exist_ok=True)
        return folder_lock(self.folder / LOCK, str(self.folder))

    def claim(
        self,
        name: str,
        sweep_digest: str,
        n_points: int,
        spec_text: str | None,
        files: Mapping[str, str] | None = None,
        spec_file: str = "sweep.toml",
    ) -> None:
        """Make the folder this sweep's, or refuse a folder that holds another sweep; write
        its ``sweep.toml`` (``spec_text``, in ``spec_file``; None: none) and the ``files``
        (name -> text) the spec names
        (the robot's, :meth:`aero_pin.sweep.spec.SweepSpec.robot_files`).

        Raises:
            ConfigError: the folder holds points of a different sweep spec, or is not a
                sweep folder but holds points.
        """
        marker = self.folder / MARKER
        if marker.is_file():
            try:
                held = load_json(marker.read_text(encoding="utf-8"), str(marker), MARKER)
            except (OSError, ValueError):
                held = {}
            if not isinstance(held, dict):
                held = {}
            if held.get("digest") != sweep_digest:
                raise ConfigError(
                    f"{self.folder} holds the points of another sweep spec "
                    f"({held.get('name', 'unreadable sweep-spec.json')!r}, digest "
                    f"{str(held.get('digest'))[:12]}...; this spec {name!r} is "
                    f"{sweep_digest[:12]}...): give a new --out folder, or delete "
                    f"{self.folder} to start over"
                )
        elif self.points_dir.is_dir() and any(self.points_dir.glob("*.json")):
            raise ConfigError(
                f"{self.folder}/points holds point files but no sweep-spec.json says which sweep "
                "they belong to; give a new --out folder"
            )
        self.points_dir.mkdir(parents=True, exist_ok=True)
        document = {
            "format": FOLDER_FORMAT,
            "name": name,
            "digest": sweep_digest,
            "points": n_points,
        }
        atomic_write_text(marker, json.dumps(document, indent=2) + "\n")
        for file_name, text in (files or {}).items():
            atomic_write_text(self.folder / file_name, text)
        if spec_text is not None:
            atomic_write_text(self.folder / spec_file, spec_text)

    def path(self, key: str) -> Path:
        """Where point ``key`` is stored."""
        return self.points_dir / f"{key}.json"

    def write(self, record: Mapping[str, Any]) -> Path:
        """Store a point record atomically (with its format and checksum)."""
        record = {"format": POINT_FORMAT, **record}
        record["checksum"] = checksum(record)
        text = json.dumps(record, indent=1, allow_nan=False) + "\n"  # metric order kept
        return atomic_write_text(self.path(record["key"]), text)

    def load(self, key: str, values: Mapping[str, Any]) -> tuple[dict | None, str | None]:
        """``(record, None)`` for a trusted record of point ``key`` with ``values``;
        ``(None, None)`` if there is none; ``(None, why)`` if the file is not to be trusted."""
        path = self.path(key)
        if path.is_symlink():
            path.unlink()  # never followed: the point is computed and written here
            return None, f"{path.name}: a symbolic link, not a point record"
        if not path.is_file():
            return None, None
        try:
            record = load_json(read_text(path, "point record"), path.name, "point record")
        except (AeroPinError, OSError, UnicodeError, ValueError) as exc:
            return None, f"{path.name}: unreadable ({type(exc).__name__})"
        if not isinstance(record, dict) or record.get("format") != POINT_FORMAT:
            return None, f"{path.name}: not a point record"
        if record.get("key") != key:
            return None, f"{path.name}: the record of another point ({record.get('key')!r})"
        if canonical_json(record.get("values")) != canonical_json(dict(values)):
            return None, f"{path.name}: another point's values"
        if record.get("checksum") != checksum(record):
            return None, f"{path.name}: checksum mismatch (altered or truncated)"
        if record.get("status") not in ("ok", "failed") or not isinstance(
            record.get("metrics"), dict
        ):
            return None, f"{path.name}: malformed record"
        return record, None

    def foreign(self, keys: Sequence[str]) -> list[str]:
        """Point files in the folder that are not among ``keys`` (never read)."""
        wanted = {f"{k}.json" for k in keys}
        return sorted(p.name for p in self.points_dir.glob("*.json") if p.name not in wanted)
