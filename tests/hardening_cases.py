"""What the hardening tests share: the files a case starts from, a saved result, the
command-line case record and its checks of what a case leaves, and ``aero-pin`` called in
this process.

``test_hardening_cli`` holds the command-line cases; ``test_hardening_api``,
``test_hardening_processes`` and ``test_hardening_disk`` the rest.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np

from aero_pin import __version__
from aero_pin.cli import main
from aero_pin.outdir import MANIFEST, verify_folder
from aero_pin.robot import generate_sidecar, generate_urdf
from aero_pin.scenarios import parse_scenario
from aero_pin.sim.runner import run_scenario

SHORT = "duration_s = 0.2\n"
FALL = """duration_s = 2.0
[fault]
reading = "multiplicative"
[[fault.schedules]]
kind = "constant"
rho = 0.0
"""
"""Every rotor lost from t = 0: the vehicle falls freely and leaves the envelope at 1.5 s."""
HUGE = """duration_s = 0.2
[initial]
velocity = [1e200, 0, 0, 0, 0, 0]
"""
"""Finite but absurd: the first envelope check stops it; its metrics are not finite (a start
that far from its target is refused before the run: a velocity is not)."""
TOO_LONG = "x" * 300


# --- files the cases start from ---------------------------------------------------------


def _robot_files(d: Path, edit: Callable[[str], str] | None = None) -> None:
    urdf = generate_urdf()
    (d / "r.urdf").write_text(edit(urdf) if edit else urdf)
    (d / "r.rotors.toml").write_text(generate_sidecar())


def _edit_once(old: str, new: str) -> Callable[[str], str]:
    def edit(text: str) -> str:
        assert old in text
        return text.replace(old, new, 1)

    return edit


AIRFRAME_MASS = '<mass value="3.85"/>'
ARM_MASS = '<mass value="0.16"/>'


def save_results(d: Path) -> Path:
    """A real 0.2 s result with its run spec, and the same written by 'another version',
    saved in ``d`` (the ``saved_result`` fixtures' folder)."""
    scenario = parse_scenario({"duration_s": 0.2}, "short", "short")
    result = run_scenario(scenario).result
    result.save(d / "result.npz")
    other = dataclasses.replace(
        result, metadata={**result.metadata, "versions": {"aero_pin": "0.0.1"}}
    )
    other.save(d / "other_version.npz")
    with np.load(d / "result.npz") as npz:
        payload = {k: npz[k] for k in npz.files}
    header = json.loads(str(payload["header_json"]))
    header["metadata"] = [1, 2, 3]
    payload["header_json"] = np.array(json.dumps(header))
    np.savez(d / "metadata_list.npz", **payload)
    return d


def _previous_output(d: Path, name: str = "run") -> None:
    """A complete earlier aero-pin output in ``d / name`` (a manifest that lists its file)."""
    folder = d / name
    folder.mkdir()
    (folder / "metrics.json").write_text("{}\n")
    manifest = {
        "format": "aero_pin.output/1",
        "run_id": "earlier",
        "complete": True,
        "exit_status": 0,
        "command": ["aero-pin"],
        "aero_pin_version": __version__,
        "written_utc": "",
        "files": [
            {"path": "metrics.json", "bytes": 3, "sha256": hashlib.sha256(b"{}\n").hexdigest()}
        ],
    }
    (folder / MANIFEST).write_text(json.dumps(manifest))


# --- what a case leaves -------------------------------------------------------------------


def only(*names: str) -> Callable[[Path], None]:
    """The case's folder holds exactly these entries (hidden ones included)."""

    def check(d: Path) -> None:
        assert sorted(p.name for p in d.iterdir()) == sorted(names)

    return check


def kept(name: str, complete: bool, files: set[str]) -> Callable[[Path], None]:
    """Folder ``name`` is a consistent aero-pin output with these files; nothing hidden."""

    def check(d: Path) -> None:
        manifest = verify_folder(d / name)
        assert manifest["complete"] is complete and manifest["run_id"] != "earlier"
        assert {f["path"] for f in manifest["files"]} == files
        assert not [p.name for p in d.iterdir() if p.name.startswith(".")]

    return check


SIM_FILES = {"result.npz", "spec.toml", "metrics.json"}


@dataclasses.dataclass(frozen=True)
class Case:
    """One command-line case: files to start from, the command, and what must come out."""

    id: str
    setup: Callable[[Path], None]
    argv: tuple[str, ...]
    code: int
    line: str
    """Pattern the single stderr line must match in full (the first line for exit 4)."""
    left: Callable[[Path], None]
    process: bool = False
    """Run as a subprocess (``run_cli``) rather than through ``cli.main`` in this process."""


def _short(d: Path) -> None:
    (d / "s.toml").write_text(SHORT)


def _with(*steps: Callable[[Path], None]) -> Callable[[Path], None]:
    def setup(d: Path) -> None:
        for step in steps:
            step(d)

    return setup


def _file(name: str, data: bytes | str = b"") -> Callable[[Path], None]:
    def setup(d: Path) -> None:
        path = d / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data if isinstance(data, bytes) else data.encode())

    return setup


def _folder(name: str) -> Callable[[Path], None]:
    return lambda d: (d / name).mkdir()


def _link(name: str, target: str) -> Callable[[Path], None]:
    return lambda d: (d / name).symlink_to(target)


def _results(*names: str) -> Callable[[Path], None]:
    def setup(d: Path) -> None:
        for name in names:
            shutil.copy(RESULTS[0] / name, d / name)

    return setup


RESULTS: list[Path] = []  # filled by the cli_results fixture


def _not_file(name: str) -> str:
    return rf"--out {name} exists and is not a folder; give a folder path \(a new folder, or an earlier aero-pin output\)"  # noqa: E501


def _refused(command: str, message: str, folder: str = "out") -> str:
    return rf"aero-pin {command}: error: {message}; nothing written to {folder}"


SIM = "aero-pin simulate: error: "


def _main(folder: Path, *argv: str) -> tuple[int, str]:
    """``aero-pin ARGV`` in this process, in ``folder``: (exit status, stderr)."""
    import contextlib
    import io

    err = io.StringIO()
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(list(argv))
    finally:
        os.chdir(cwd)
    return code, err.getvalue()


def _hidden(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))
