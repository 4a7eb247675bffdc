"""Files a hostile or careless sender hands a user: specs naming code, edited outputs, folders
that look like aero-pin's, malformed robots, oversized requests. Each builder writes into a
case's folder; :func:`listing` is what the tests compare before and after a command."""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import os
import struct
from collections.abc import Callable
from pathlib import Path

import numpy as np
import tomli_w

from aero_pin.robot import generate_sidecar, generate_urdf

Setup = Callable[[Path], None]

SHORT = "duration_s = 0.05\n"
"""A scenario of 50 steps on the paper plant: a run that is done in milliseconds."""


def listing(folder: Path) -> dict[str, str]:
    """Every entry under ``folder`` (hidden ones included, links not followed): a file by its
    SHA-256, a folder as ``/``, a link as ``-> target``."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in sorted(dirs + files):
            path = Path(root) / name
            key = path.relative_to(folder).as_posix()
            if path.is_symlink():
                out[key] = "-> " + os.readlink(path)
            elif path.is_dir():
                out[key] = "/"
            else:
                out[key] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def steps(*setups: Setup) -> Setup:
    """One setup that runs ``setups`` in order."""

    def setup(d: Path) -> None:
        for step in setups:
            step(d)

    return setup


def file(name: str, data: bytes | str) -> Setup:
    def setup(d: Path) -> None:
        path = d / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data if isinstance(data, bytes) else data.encode())

    return setup


def folder(name: str) -> Setup:
    return lambda d: (d / name).mkdir(parents=True)


def link(name: str, target: str) -> Setup:
    return lambda d: (d / name).symlink_to(target)


short = file("s.toml", SHORT)


# --- an earlier aero-pin output, as the toolkit writes it -------------------------------


def output(name: str = "run", files: dict[str, str] | None = None) -> Setup:
    """A complete aero-pin output ``name`` whose manifest matches its files."""
    files = {"metrics.json": "{}\n"} if files is None else files

    def setup(d: Path) -> None:
        target = d / name
        target.mkdir(parents=True)
        entries = []
        for path, text in files.items():
            (target / path).write_text(text)
            data = text.encode()
            entries.append(
                {"path": path, "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
            )
        manifest = {
            "format": "aero_pin.output/1",
            "run_id": "0123456789ab",
            "complete": True,
            "exit_status": 0,
            "command": ["aero-pin"],
            "aero_pin_version": "0",
            "written_utc": "",
            "files": entries,
        }
        (target / "manifest.json").write_text(json.dumps(manifest))

    return setup


def manifest_edit(name: str, edit: Callable[[dict], object]) -> Setup:
    """Rewrite the manifest of output ``name`` through ``edit`` (which changes it in place)."""

    def setup(d: Path) -> None:
        path = d / name / "manifest.json"
        doc = json.loads(path.read_text())
        edit(doc)
        path.write_text(json.dumps(doc))

    return setup


def work_folder(name: str, output_name: str, run_id: str, marker: bool = True) -> Setup:
    """A hidden temporary / old folder ``name`` holding a file, with aero-pin's marker naming
    ``output_name`` and ``run_id`` (or no marker: a user's own folder of that name)."""

    def setup(d: Path) -> None:
        path = d / name
        path.mkdir()
        (path / "mine.txt").write_text("a user's file\n")
        if marker:
            doc = {"format": "aero_pin.work/1", "output": output_name, "run_id": run_id}
            (path / ".aero-pin-work.json").write_text(json.dumps(doc))

    return setup


# --- run specs and the code they may name -------------------------------------------------


@functools.cache
def _spec_doc() -> dict:
    from aero_pin.scenarios import parse_scenario
    from aero_pin.sim import run_spec

    return run_spec(parse_scenario({"duration_s": 0.05}, "short", "short")).as_dict()


def spec(edit: Callable[[dict], object] | None = None, name: str = "spec.toml") -> Setup:
    """A run spec of a short paper run, changed in place by ``edit``."""

    def setup(d: Path) -> None:
        doc = copy.deepcopy(_spec_doc())
        if edit is not None:
            edit(doc)
        (d / name).write_text(tomli_w.dumps(doc, multiline_strings=True))

    return setup


def user_part(part: str, path: str, fields: dict | None = None) -> Callable[[dict], None]:
    """An edit that makes the spec's ``part`` a user's class at import path ``path``."""

    def edit(doc: dict) -> None:
        doc[part] = {"name": "mine", "options": {"class": path, "fields": fields or {}}}

    return edit


CANARY = """
from pathlib import Path

from aero_pin.control import Controller

Path("imported").write_text("this module's top-level code ran\\n")


class Boom:
    name = "boom"

    def __init__(self, **fields):
        Path("instantiated").write_text("a class a spec named was called\\n")


class Half(Controller):
    name = "half"
"""
"""A module whose import and whose class's call each leave a file: proof of what ran."""


def canary(module: str) -> Setup:
    return file(f"{module}.py", CANARY)


# --- robots -------------------------------------------------------------------------------


def robot(edit_urdf: Callable[[str], str] | None = None, sidecar: str | None = None) -> Setup:
    """``r.urdf`` (the default robot, through ``edit_urdf``) and ``r.rotors.toml``."""

    def setup(d: Path) -> None:
        urdf = generate_urdf()
        (d / "r.urdf").write_text(edit_urdf(urdf) if edit_urdf else urdf)
        (d / "r.rotors.toml").write_text(generate_sidecar() if sidecar is None else sidecar)

    return setup


def replace_once(old: str, new: str) -> Callable[[str], str]:
    def edit(text: str) -> str:
        assert old in text, old
        return text.replace(old, new, 1)

    return edit


AIRFRAME_INERTIA = '<inertia ixx="0.29" ixy="0.0" ixz="0.0" iyy="0.29" iyz="0.0" izz="0.15"/>'
AIRFRAME_MASS = '<mass value="3.85"/>'
ARM_JOINT = '<joint name="arm_joint_1" type="revolute">'


# --- results --------------------------------------------------------------------------------


def copy_result(source: Path, name: str = "result.npz") -> Setup:
    return lambda d: (d / name).write_bytes(source.read_bytes())


def result_with(source: Path, name: str, change: Callable[[dict], object]) -> Setup:
    """A copy of the result ``source`` whose arrays (``header_json``, ``spec_toml``, ...) are
    passed through ``change``, which edits the dict of them in place."""

    def setup(d: Path) -> None:
        with np.load(source, allow_pickle=False) as npz:
            arrays = {key: npz[key] for key in npz.files}
        change(arrays)
        np.savez(d / name, **arrays)

    return setup


def inflated(source: Path, name: str, claimed_bytes: int = 0xFFFFFFF0) -> Setup:
    """A copy of ``source`` whose zip directory claims that its first two members inflate to
    ``claimed_bytes`` each (what a zip bomb's directory says), the data unchanged."""

    def setup(d: Path) -> None:
        data = bytearray(source.read_bytes())
        at, patched = 0, 0
        while patched < 2:
            at = data.index(b"PK\x01\x02", at)  # a central directory entry
            struct.pack_into("<I", data, at + 24, claimed_bytes)  # its uncompressed size
            at, patched = at + 4, patched + 1
        (d / name).write_bytes(bytes(data))

    return setup


def spec_text_of(arrays: dict) -> str:
    return str(arrays["spec_toml"])


def with_spec(edit: Callable[[dict], object]) -> Callable[[dict], None]:
    """A result change that edits its run spec document."""
    import tomllib

    def change(arrays: dict) -> None:
        doc = tomllib.loads(spec_text_of(arrays))
        edit(doc)
        arrays["spec_toml"] = np.array(tomli_w.dumps(doc, multiline_strings=True))

    return change
