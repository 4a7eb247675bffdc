"""Atomic file output: results are never half-written.

Each writer writes to a temporary file in the destination folder, then renames it over
the target (``os.replace`` is atomic on POSIX), so a crash leaves the old file or nothing.
"""

from __future__ import annotations

import errno
import json
import math
import os
import tempfile
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from aero_pin.exceptions import (
    ConfigError,
    FileAccessError,
    LimitExceeded,
    ModelFileNotFoundError,
    NonFiniteError,
)

MAX_NESTING = 32
"""Deepest nesting of tables and arrays a TOML or JSON input may have (the deepest a
shipped document has is 6)."""


def atomic_write(path: str | Path, write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp_path)``, then rename ``tmp_path`` onto ``path``.

    The temporary file is removed if ``write`` raises (or an interrupt arrives).

    Raises:
        FileAccessError: an OS error while writing (a full disk, a read-only file system),
            naming ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    short = path.name if len(path.name) <= 100 else path.name[:100]  # the name must fit
    fd, tmp = tempfile.mkstemp(prefix=f".{short}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    umask = os.umask(0)
    os.umask(umask)
    tmp_path.chmod(0o666 & ~umask)  # mkstemp makes 0600; results are meant to be shared
    try:
        write(tmp_path)
        os.replace(tmp_path, path)
    except OSError as exc:
        tmp_path.unlink(missing_ok=True)
        if isinstance(exc, FileAccessError):
            raise
        raise FileAccessError(
            f"{path}: cannot write: {exc.strerror or exc}", exc.errno, str(path)
        ) from None
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return path


def read_text(path: str | Path, what: str, errors: str = "strict") -> str:
    """The UTF-8 text of ``path``; the package's own one-line errors otherwise.

    ``errors`` is ``str.decode``'s: "strict" refuses a file that is not UTF-8, "replace"
    reads it with replacement characters.

    Raises:
        ModelFileNotFoundError: no such file.
        ConfigError: not UTF-8.
        FileAccessError: not readable (permission, I/O error, a name too long).
    """
    path = Path(path)
    try:
        exists = path.is_file()
    except OSError as exc:  # is_file() swallows most errors, not every one
        raise FileAccessError(
            f"{path}: cannot read the {what}: {exc.strerror}", exc.errno, str(path)
        ) from None
    if not exists:
        if path.is_dir():
            raise FileAccessError(
                f"{path}: the {what} is a folder, not a file", errno.EISDIR, str(path)
            )
        raise ModelFileNotFoundError(f"{what} not found: {path}")
    try:
        return path.read_text(encoding="utf-8", errors=errors)
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{path}: the {what} is not UTF-8 text (byte {exc.start}: {exc.reason})"
        ) from None
    except OSError as exc:
        raise FileAccessError(
            f"{path}: cannot read the {what}: {exc.strerror}", exc.errno, str(path)
        ) from None


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def atomic_write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON to ``path`` atomically (NaN is refused)."""
    text = json.dumps(obj, indent=2, sort_keys=False, allow_nan=False) + "\n"
    return atomic_write_text(path, text)


def finite_or_null(obj: Any) -> Any:
    """``obj`` with every float that is not finite (NaN, inf) replaced by None (JSON ``null``),
    through dicts, lists and tuples: the metrics of a diverged run are written, not refused."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {key: finite_or_null(value) for key, value in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite_or_null(value) for value in obj]
    return obj


def nesting_depth(doc: Any) -> int:
    """How deeply tables (dicts) and arrays (lists) nest in ``doc`` (a scalar is 0), found
    without recursion."""
    deepest, todo = 0, [(doc, 1)]
    while todo:
        value, depth = todo.pop()
        children = value.values() if isinstance(value, dict) else value
        if isinstance(value, dict | list):
            deepest = max(deepest, depth)
            todo.extend((child, depth + 1) for child in children)
    return deepest


def load_toml(
    text: str,
    source: str,
    error: type[Exception] = ConfigError,
    malformed: str = "malformed TOML",
) -> dict[str, Any]:
    """A TOML document, with one-line errors naming ``source``: malformed TOML
    (``"{source}: {malformed}: {tomllib's message}"``), or tables and arrays nested deeper
    than :data:`MAX_NESTING` (which would otherwise exhaust the parser's recursion).

    Raises:
        error: malformed TOML, or nested too deeply (:class:`LimitExceeded` when ``error`` is
            :class:`ConfigError`).
    """
    limit: Any = LimitExceeded if error is ConfigError else error
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{source}: {malformed}: {exc}") from None
    except RecursionError:
        raise limit(
            f"{source}: tables or arrays nested too deeply to read; the limit is "
            f"{MAX_NESTING} levels"
        ) from None
    depth = nesting_depth(doc)
    if depth > MAX_NESTING:
        raise limit(
            f"{source}: tables or arrays nested {depth} levels deep; the limit is {MAX_NESTING}"
        )
    return doc


def _no_constant(name: str) -> float:
    raise NonFiniteError(f"{name} is not a JSON number; give a finite number")


def load_json(text: str, source: str, what: str) -> Any:
    """A JSON document that holds finite numbers only (``NaN``, ``Infinity`` refused: the
    standard has neither), nested at most :data:`MAX_NESTING` deep.

    Raises:
        ConfigError: malformed JSON; NonFiniteError: NaN or an infinity; LimitExceeded: nested
            too deeply.
    """
    try:
        doc = json.loads(text, parse_constant=_no_constant)
    except NonFiniteError as exc:
        raise NonFiniteError(f"{source}: the {what} holds {exc}") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{source}: malformed {what} JSON: {exc}") from None
    except RecursionError:
        raise LimitExceeded(
            f"{source}: the {what} nests too deeply to read; the limit is {MAX_NESTING} levels"
        ) from None
    depth = nesting_depth(doc)
    if depth > MAX_NESTING:
        raise LimitExceeded(
            f"{source}: the {what} nests {depth} levels deep; the limit is {MAX_NESTING}"
        )
    return doc
