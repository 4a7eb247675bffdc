"""Hostile input, end to end: every failure a user can cause is one line with the package's
own message, a known exit status and a known state on disk.

Each command-line case asserts the exit status, the exact one-line message (a pattern
matched against the whole line) and what is left on disk. Those marked ``process`` run as
subprocesses (``tests.conftest.run_cli``), all started at once by one fixture; the others
call ``aero_pin.cli.main`` in this process (``tests.conftest.cli_main``: the same code path,
without the second of start-up each process costs), so that the suite stays fast. The API
cases assert the exception class (and its builtin base) and the message. Then, in
subprocesses: two ``simulate`` runs on one folder, SIGTERM / SIGINT (inherited ignored) during
a run, a SIGKILL's leftovers; and a full disk and a read-only mount (tmpfs mounts, skipped
with the reason where mounting is not allowed).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import types
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from aero_pin import __version__, load_robot
from aero_pin.arrays import QUATERNION_TOLERANCE
from aero_pin.cli import main
from aero_pin.coupling import arm_terms, reaction_wrench
from aero_pin.exceptions import (
    AeroPinWarning,
    DimensionError,
    FileAccessError,
    InputTypeError,
    NonFiniteError,
    NonPhysicalModelError,
    QuaternionError,
    RobotModelError,
    RunTooLarge,
    ScenarioError,
    SimulationDiverged,
)
from aero_pin.io import finite_or_null, read_text
from aero_pin.outdir import MANIFEST, verify_folder
from aero_pin.robot import generate_sidecar, generate_urdf
from aero_pin.scenarios import load_scenario, parse_scenario
from aero_pin.sim import SimResult
from aero_pin.sim.loop import ENVELOPE_FALL_M, LOG_MEMORY_LIMIT_BYTES
from aero_pin.sim.runner import run, run_scenario
from aero_pin.sim.spec import run_spec
from tests.conftest import cli_main, run_cli

# The module's fixtures (the subprocess cases started at once, a saved result, the warm
# kernels of the signal tests) are computed once: the module runs on one xdist worker.
pytestmark = pytest.mark.xdist_group("hardening")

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


@pytest.fixture(scope="module")
def saved_result(tmp_path_factory) -> Path:
    """A real 0.2 s result with its run spec, and the same written by 'another version'."""
    d = tmp_path_factory.mktemp("results")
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
CASES = [
    # --- output folders, checked before anything runs, for every command --------------
    *(
        Case(
            f"out_is_a_file_{command}",
            _with(_file("afile", "keep"), _short),
            (command, *extra, "--out", "afile"),
            2,
            f"aero-pin {command}: error: " + _not_file("afile"),
            only("afile", "s.toml"),
        )
        for command, extra in (
            ("simulate", ("s.toml",)),
            ("reproduce", ()),
            ("coupling", ()),
            ("paper", ()),
            ("fidelity", ()),
            ("validate", ()),
        )
    ),
    Case(
        "out_is_a_file_simulate_process",
        _with(_file("afile", "keep"), _short),
        ("simulate", "s.toml", "--out", "afile"),
        2,
        "aero-pin simulate: error: " + _not_file("afile"),
        only("afile", "s.toml"),
        process=True,
    ),
    Case(
        "out_empty",
        _short,
        ("simulate", "s.toml", "--out", ""),
        2,
        SIM + r"--out '' is an empty path; give the folder to write, e\.g\. --out runs/exp1",
        only("s.toml"),
    ),
    Case(
        "out_current_folder",
        _short,
        ("simulate", "s.toml", "--out", "."),
        2,
        SIM + r"--out \. is the current folder or holds it; give a folder of its own "
        r"\(e\.g\. --out out\)",
        only("s.toml"),
    ),
    Case(
        "out_holds_user_files",
        _with(_short, _file("mine/notes.txt", "mine")),
        ("simulate", "s.toml", "--out", "mine"),
        2,
        SIM + r"--out mine is not an aero-pin output folder \(it holds notes\.txt and no "
        r"manifest\.json\); aero-pin replaces the whole folder, so give a new folder or move "
        r"those files away \(or pass --force to replace it\)",
        lambda d: (only("mine", "s.toml")(d), only("notes.txt")(d / "mine")),
    ),
    Case(
        "out_output_with_an_extra_file",
        _with(_short, _previous_output, _file("run/extra.txt")),
        ("simulate", "s.toml", "--out", "run"),
        2,
        SIM + r"--out run no longer matches its manifest\.json \(extra\.txt is not in its "
        r"manifest\.json\); aero-pin replaces only its own unchanged output, so give a new "
        r"folder or move your files away \(or pass --force to replace it\)",
        lambda d: only("extra.txt", "manifest.json", "metrics.json")(d / "run"),
    ),
    Case(
        "out_inside_a_file",
        _with(_short, _file("afile")),
        ("simulate", "s.toml", "--out", "afile/run"),
        2,
        SIM + r"--out afile/run: /\S+/afile is a file, so no folder can be made inside it",
        only("afile", "s.toml"),
    ),
    Case(
        "out_name_too_long",
        _short,
        ("simulate", "s.toml", "--out", TOO_LONG),
        2,
        SIM + r"--out x{40}\.\.\.: the folder name is 300 bytes long; this file system allows "
        r"at most 255",
        only("s.toml"),
    ),
    Case(
        "out_path_too_long",
        _short,
        ("simulate", "s.toml", "--out", "/".join(["y" * 200] * 25)),
        2,
        SIM + r"--out y{40}\.\.\.: the path is \d+ bytes long; this file system allows paths "
        r"of at most 4096 bytes, files inside included",
        only("s.toml"),
    ),
    # --- inputs that cannot be read -----------------------------------------------------
    Case(
        "scenario_not_utf8",
        _file("bad.toml", b"duration_s = 0.2 # \xff\xfe\n"),
        ("simulate", "bad.toml", "--out", "out"),
        2,
        _refused(
            "simulate",
            r"bad\.toml: the scenario file is not UTF-8 text \(byte 19: invalid start byte\)",
        ),
        only("bad.toml"),
    ),
    Case(
        "scenario_io_error",
        _link("eio.toml", "/proc/self/mem"),  # reading it fails with EIO
        ("simulate", "eio.toml", "--out", "out"),
        2,
        _refused("simulate", r"eio\.toml: cannot read the scenario file: Input/output error"),
        only("eio.toml"),
        process=True,
    ),
    Case(
        "scenario_is_a_folder",
        _folder("scenarios.toml"),
        ("simulate", "scenarios.toml", "--out", "out"),
        2,
        _refused("simulate", r"scenarios\.toml: the scenario file is a folder, not a file"),
        only("scenarios.toml"),
    ),
    Case(
        "scenario_name_too_long",
        lambda d: None,
        ("simulate", TOO_LONG + ".toml", "--out", "out"),
        2,
        _refused("simulate", r"x{300}\.toml: cannot read the scenario file: File name too long"),
        only(),
    ),
    Case(
        "spec_not_utf8",
        _file("spec.toml", b"\xc3\x28"),
        ("simulate", "--spec", "spec.toml", "--out", "out"),
        2,
        _refused(
            "simulate",
            r"spec\.toml: the run spec is not UTF-8 text \(byte 0: invalid continuation byte\)",
        ),
        only("spec.toml"),
    ),
    Case(
        "urdf_is_a_folder",
        _folder("robot.urdf"),
        ("coupling", "--urdf", "robot.urdf", "--out", "out"),
        2,
        _refused("coupling", r"robot\.urdf: the URDF is a folder, not a file"),
        only("robot.urdf"),
    ),
    Case(
        "sidecar_xyz_not_numbers",
        _with(
            _robot_files,
            lambda d: (d / "r.rotors.toml").write_text(
                generate_sidecar().replace(
                    'frame = "rotor_1"',
                    'frame = "rotor_1"\nparent_link = "base_link"\nxyz_m = "abc"',
                    1,
                )
            ),
        ),
        ("coupling", "--urdf", "r.urdf", "--out", "out"),
        2,
        _refused(
            "coupling",
            r"r\.rotors\.toml: rotors\[1\]\.xyz_m = 'abc'; need a list of 3 finite numbers",
        ),
        only("r.urdf", "r.rotors.toml"),
    ),
    Case(
        "result_metadata_not_a_table",
        _results("metadata_list.npz"),
        ("view", "metadata_list.npz", "--html", "v.html"),
        2,
        r"aero-pin view: error: metadata_list\.npz is not a readable aero_pin result: its "
        r"metadata is not a table",
        only("metadata_list.npz"),
    ),
    Case(
        "result_is_a_folder",
        _folder("run.npz"),
        ("view", "run.npz", "--html", "v.html"),
        2,
        r"aero-pin view: error: run\.npz is a folder; give a result file \(\.npz\)",
        only("run.npz"),
    ),
    # --- models no body can have (urdfdom would read the bad texts as 0) ----------------
    *(
        Case(
            f"urdf_airframe_mass_{text}",
            lambda d, text=text: _robot_files(
                d, _edit_once(AIRFRAME_MASS, f'<mass value="{text}"/>')
            ),
            ("coupling", "--urdf", "r.urdf", "--out", "out"),
            2,
            _refused(
                "coupling",
                rf"r\.urdf: link 'base_link' has <mass value='{text}'/>, which {why}; a mass "
                r"must be a finite number >= 0 \(urdfdom would silently read it as 0\)",
            ),
            only("r.urdf", "r.rotors.toml"),
        )
        for text, why in (
            ("nan", "is not finite"),
            ("inf", "is not finite"),
            ("abc", "is not a number"),
        )
    ),
    Case(
        "urdf_negative_arm_mass",
        lambda d: _robot_files(d, _edit_once(ARM_MASS, '<mass value="-0.16"/>')),
        ("coupling", "--urdf", "r.urdf", "--out", "out"),
        2,
        _refused("coupling", r"r\.urdf: link 'arm_link_1' has mass -0\.16 kg; a mass must be >= 0"),
        only("r.urdf", "r.rotors.toml"),
    ),
    Case(
        "urdf_airframe_massless",
        lambda d: _robot_files(d, _edit_once(AIRFRAME_MASS, '<mass value="0"/>')),
        ("simulate", "paper-exp1", "--plant", "multibody", "--urdf", "r.urdf", "--out", "out"),
        2,
        _refused(
            "simulate",
            r"r\.urdf: the airframe 'base_link' \(with the links fixed to it\) has mass 0 kg; "
            r"it must be finite and > 0",
        ),
        only("r.urdf", "r.rotors.toml"),
    ),
    Case(
        "urdf_negative_inertia",
        lambda d: _robot_files(d, _edit_once('izz="0.15"', 'izz="-0.9"')),
        ("reproduce", "--urdf", "r.urdf", "--out", "out"),
        2,
        _refused(
            "reproduce",
            r"r\.urdf: link 'base_link' has an inertia with principal moments -0\.9, 0\.29, "
            r"0\.29 kg m\^2; an inertia must be positive semidefinite \(no negative moment\)",
        ),
        only("r.urdf", "r.rotors.toml"),
    ),
    Case(
        "validate_reports_a_nan_mass",
        lambda d: _robot_files(d, _edit_once(AIRFRAME_MASS, '<mass value="nan"/>')),
        ("validate", "--urdf", "r.urdf", "--out", "v"),
        4,
        r"aero-pin validate: FAIL link_masses: link 'base_link' has mass nan; it must be finite",
        kept("v", True, {"validation.json", "validation.md"}),
    ),
    # --- sizes: refused before the run, naming duration_s and control_rate_hz -----------
    Case(
        "duration_1e9",
        _file("long.toml", "duration_s = 1e9\n"),
        ("simulate", "long.toml", "--out", "out"),
        2,
        _refused(
            "simulate",
            r"scenario 'long': duration_s = 1e\+09 s at control_rate_hz = 1000 Hz is "
            r"1000000000000 steps \(1000000000001 samples x 1 batch member\); its logs would "
            r"need about 2\.68e\+05 GiB, above the limit of 4 GiB; shorten duration_s, lower "
            r"control_rate_hz or log every n-th sample \(log_every\)",
        ),
        only("long.toml"),
    ),
    Case(
        "duration_30000_multibody",
        _file("long.toml", "duration_s = 30000\n"),
        ("simulate", "long.toml", "--plant", "multibody", "--out", "out"),
        2,
        _refused(
            "simulate",
            r"scenario 'long': duration_s = 30000 s at control_rate_hz = 1000 Hz is 30000000 "
            r"steps \(30000001 samples x 1 batch member\); its logs would need about 19\.7 GiB, "
            r"above the limit of 4 GiB; .*",
        ),
        only("long.toml"),
    ),
    Case(
        "reproduce_duration_too_long",
        lambda d: None,
        ("reproduce", "--duration", "1e8", "--out", "out"),
        2,
        _refused(
            "reproduce",
            r"scenario 'paper-exp1': duration_s = 1e\+08 s at control_rate_hz = 1000 Hz .*",
        ),
        only(),
    ),
    Case(
        "reproduce_duration_negative",
        lambda d: None,
        ("reproduce", "--duration", "-1", "--out", "out"),
        2,
        _refused("reproduce", r".*duration_s = -1\.0 is not allowed: .*"),
        only(),
    ),
    # --- runs that fail physically: exit 3, partial result and metrics kept -------------
    Case(
        "diverged_fall",
        _file("fall.toml", FALL),
        ("simulate", "fall.toml", "--out", "fall"),
        3,
        SIM + r"simulation diverged: the vehicle fell 1[01](\.\d+)? m below its initial height by "
        r"t = 1\.501 s \(the envelope allows 10 m\); kept 1501 samples \(partial result "
        r"written\)",
        kept("fall", False, SIM_FILES),
    ),
    Case(
        "diverged_huge_into_a_used_folder",
        _with(_file("huge.toml", HUGE), _previous_output),
        ("simulate", "huge.toml", "--out", "run"),
        3,
        SIM + r"simulation diverged: channel x position = 1e\+197 by t = 0\.001 s \(\|value\| "
        r"above 1e\+06\); kept 1 samples \(partial result written\)",
        kept("run", False, SIM_FILES),
    ),
    # --- view --html: a file, written atomically, checked first --------------------------
    Case(
        "html_is_a_folder",
        _with(_results("result.npz"), _folder("pages")),
        ("view", "result.npz", "--html", "pages"),
        2,
        r"aero-pin view: error: --html pages is a folder; give the page's file name, e\.g\. "
        r"--html replay\.html",
        only("result.npz", "pages"),
    ),
    Case(
        "html_inside_a_file",
        _with(_results("result.npz"), _file("afile")),
        ("view", "result.npz", "--html", "afile/v.html"),
        2,
        r"aero-pin view: error: --html afile/v\.html: afile is a file, so no page can be "
        r"written inside it",
        only("result.npz", "afile"),
    ),
    Case(
        "html_name_too_long",
        _results("result.npz"),
        ("view", "result.npz", "--html", TOO_LONG + ".html"),
        2,
        r"aero-pin view: error: --html x{40}\.\.\.: a name in it is 305 bytes long; this file "
        r"system allows at most 255",
        only("result.npz"),
    ),
    Case(
        "result_of_another_version_warns",
        _results("other_version.npz"),
        ("view", "other_version.npz", "--html", "v.html"),
        0,
        r"aero-pin view: warning: other_version\.npz was written by aero_pin 0\.0\.1; this is "
        rf"aero_pin {re.escape(__version__)}: it loads, but its numbers may differ from a "
        r"rerun with this version",
        only("other_version.npz", "v.html"),
        process=True,
    ),
    Case(
        "diverged_fall_process",
        _file("fall.toml", FALL),
        ("simulate", "fall.toml", "--out", "fall"),
        3,
        SIM + r"simulation diverged: the vehicle fell 1[01](\.\d+)? m below its initial height "
        r"by t = 1\.501 s \(the envelope allows 10 m\); kept 1501 samples \(partial result "
        r"written\)",
        kept("fall", False, SIM_FILES),
        process=True,
    ),
]


@pytest.fixture(scope="module")
def cli_results(tmp_path_factory, saved_result):
    """The subprocess cases, all started at once, each in its own folder: id -> process."""
    RESULTS[:] = [saved_result]
    base = tmp_path_factory.mktemp("cli_cases")
    cases = [case for case in CASES if case.process]
    for case in cases:
        (base / case.id).mkdir()
        case.setup(base / case.id)
    with ThreadPoolExecutor(max_workers=len(cases)) as pool:
        futures = {
            case.id: pool.submit(run_cli, *case.argv, cwd=base / case.id, timeout=120)
            for case in cases
        }
        return {key: (base / key, future.result()) for key, future in futures.items()}


def test_there_are_at_least_40_cases():
    assert len(CASES) + len(API_CASES) >= 40
    assert {c.argv[0] for c in CASES} >= {
        "simulate",
        "reproduce",
        "coupling",
        "paper",
        "fidelity",
        "validate",
        "view",
    }


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_cli_case(case, request, saved_result, tmp_path, capfd):
    if case.process:
        folder, done = request.getfixturevalue("cli_results")[case.id]
    else:
        RESULTS[:] = [saved_result]
        folder = tmp_path / "case"
        folder.mkdir()
        case.setup(folder)
        done = cli_main(*case.argv, cwd=folder, capture=capfd)
    assert "Traceback" not in done.stderr, done.stderr
    lines = done.stderr.strip().splitlines()
    assert done.returncode == case.code, done.stderr
    if case.code != 4:  # validate prints one line per failed check
        assert len(lines) == 1, done.stderr
    assert re.fullmatch(case.line, lines[0]), lines[0]
    case.left(folder)


def test_diverged_metrics_are_null_where_not_finite(tmp_path, monkeypatch, capsys):
    (tmp_path / "huge.toml").write_text(HUGE)
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "huge.toml", "--out", "run"]) == 3
    out = capsys.readouterr().out  # the messages name --out, not the temporary folder
    assert out.endswith("; wrote run/result.npz, spec.toml and metrics.json\n")
    assert ".tmp" not in out
    metrics = json.loads((tmp_path / "run/metrics.json").read_text())
    # the one sample kept is the start, on target; the envelope stopped the run before the
    # 1e200 m/s had moved it (the next state, 1e197 m, is what the message names)
    assert metrics["channels"]["x"]["final_error"] == 0.0
    assert metrics["channels"]["x"]["chattering_hf_rms"] is None  # NaN, written as null
    assert SimResult.load(tmp_path / "run/result.npz").complete is False


# --- the API: the package's own exceptions, each also the builtin that fits --------------


def _q(robot, quat):
    q = robot.configuration()
    q[3:7] = quat
    return q


API_CASES = [
    (
        "wrench_q_string",
        lambda r, v: reaction_wrench(r, "abc", v, v),
        InputTypeError,
        TypeError,
        r"q = 'abc' \(str\); need an array of real numbers",
    ),
    (
        "wrench_robot_none",
        lambda r, v: reaction_wrench(None, r.configuration(), v, v),
        InputTypeError,
        TypeError,
        r"reaction_wrench: robot = None \(NoneType\); need an AerialRobot "
        r"\(aero_pin\.load_robot\(\)\)",
    ),
    (
        "wrench_quaternion_not_unit",
        lambda r, v: reaction_wrench(r, _q(r, (10, 0, 0, 10)), v, v),
        QuaternionError,
        ValueError,
        r"q\[3:7\] \(the base quaternion x, y, z, w\) = \(10\.0, 0\.0, 0\.0, 10\.0\) has norm "
        r"14\.1421356; a rotation needs a unit quaternion \(\| \|q\| - 1 \| <= 1e-06\); "
        r"normalise it first",
    ),
    (
        "wrench_quaternion_zero",
        lambda r, v: reaction_wrench(r, _q(r, (0, 0, 0, 0)), v, v),
        QuaternionError,
        ValueError,
        r".* = \(0\.0, 0\.0, 0\.0, 0\.0\) has norm 0; a rotation needs a unit quaternion .*",
    ),
    (
        "wrench_quaternion_just_outside",
        lambda r, v: reaction_wrench(r, _q(r, (0, 0, 0, 1 + 3 * QUATERNION_TOLERANCE)), v, v),
        QuaternionError,
        ValueError,
        r".* has norm 1\.000003; .*",
    ),
    (
        "wrench_q_nan",
        lambda r, v: reaction_wrench(r, _q(r, (0, 0, 0, 1)) * np.r_[np.nan, np.ones(8)], v, v),
        NonFiniteError,
        ValueError,
        r"q\[0\] = nan; every entry must be a finite number",
    ),
    (
        "wrench_v_inf",
        lambda r, v: reaction_wrench(r, r.configuration(), v + np.inf, v),
        NonFiniteError,
        ValueError,
        r"v\[0\] = inf; every entry must be a finite number",
    ),
    (
        "wrench_bool_array",
        lambda r, v: reaction_wrench(r, r.configuration().astype(bool), v, v),
        InputTypeError,
        TypeError,
        r"q is an array of booleans; need real numbers",
    ),
    (
        "wrench_a_wrong_size",
        lambda r, v: reaction_wrench(r, r.configuration(), v, v[:6]),
        DimensionError,
        ValueError,
        r"a has shape \(6,\); it must be \(8,\)",
    ),
    (
        "three_arm_angles",
        lambda r, v: r.configuration(q_arm_rad=[0.1, 0.2, 0.3]),
        DimensionError,
        ValueError,
        r"q_arm_rad \(one angle per arm joint of 'aero_pin_hexarotor'\) has shape \(3,\); it "
        r"must be \(2,\)",
    ),
    (
        "configuration_quaternion",
        lambda r, v: r.configuration(quaternion_xyzw=(0, 0, 0, 2)),
        QuaternionError,
        ValueError,
        r"quaternion_xyzw = \(0\.0, 0\.0, 0\.0, 2\.0\) has norm 2; .*",
    ),
    (
        "arm_terms_robot_none",
        lambda r, v: arm_terms(None, np.zeros(2), np.zeros(2)),
        InputTypeError,
        TypeError,
        r"arm_terms: robot = None .*",
    ),
    (
        "arm_terms_complex",
        lambda r, v: arm_terms(r, np.zeros(2) + 1j, np.zeros(2)),
        InputTypeError,
        TypeError,
        r"q_arm = array\(\[0\.\+1\.j, 0\.\+1\.j\]\) \(dtype complex128\); need real numbers",
    ),
    (
        "load_robot_int",
        lambda r, v: load_robot(123),
        InputTypeError,
        TypeError,
        r"urdf = 123 \(int\); give the path of a file \(str or pathlib\.Path\), or None for the "
        r"default",
    ),
    (
        "load_robot_rotors_float",
        lambda r, v: load_robot(None, 4.5),
        InputTypeError,
        TypeError,
        r"rotors = 4\.5 \(float\); give the path of a file .*",
    ),
    (
        "load_scenario_none",
        lambda r, v: load_scenario(None),
        InputTypeError,
        TypeError,
        r"scenario = None \(NoneType\); give a shipped name \(paper-exp1, paper-exp2, "
        r"paper-observer\) or the path of a \.toml file",
    ),
]


@pytest.mark.parametrize(
    ("call", "cls", "builtin", "message"),
    [case[1:] for case in API_CASES],
    ids=[case[0] for case in API_CASES],
)
def test_api_case(robot, call, cls, builtin, message):
    v = np.zeros(robot.model.nv)
    with pytest.raises(cls) as err:
        call(robot, v)
    assert isinstance(err.value, builtin)
    assert re.fullmatch(message, str(err.value)), str(err.value)


def test_a_unit_quaternion_within_the_tolerance_is_taken_as_it_is(robot):
    v = np.zeros(robot.model.nv)
    exact = reaction_wrench(robot, robot.configuration(), v, v)
    near = reaction_wrench(robot, _q(robot, (0, 0, 0, 1 + 0.5 * QUATERNION_TOLERANCE)), v, v)
    np.testing.assert_allclose(near, exact, rtol=1e-5)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (_edit_once(AIRFRAME_MASS, '<mass value="nan"/>'), r"<mass value='nan'/>, which is not"),
        (_edit_once(AIRFRAME_MASS, '<mass value=" abc"/>'), r"which is not a number"),
        (_edit_once('ixx="0.29"', 'ixx="inf"'), r"<inertia ixx='inf'>, which is not finite"),
        (_edit_once(ARM_MASS, '<mass value="-1e-9"/>'), r"has mass -1e-09 kg; a mass must be"),
    ],
    ids=["mass_nan", "mass_text", "inertia_inf", "arm_mass_negative"],
)
def test_load_robot_refuses_non_physical_inertials(tmp_path, edit, match):
    _robot_files(tmp_path, edit)
    with pytest.raises(NonPhysicalModelError, match=match) as err:
        load_robot(tmp_path / "r.urdf")
    assert isinstance(err.value, RobotModelError) and isinstance(err.value, ValueError)
    # aero-pin validate loads it anyway, to report it as a failed check
    assert load_robot(tmp_path / "r.urdf", check_physical=False).model.nq == 9


def test_unreadable_and_non_utf8_inputs_are_one_line_errors(tmp_path, monkeypatch):
    bad = tmp_path / "s.toml"
    bad.write_bytes(b"\x80")
    with pytest.raises(ScenarioError, match=r"s\.toml: the scenario file is not UTF-8"):
        load_scenario(bad)

    def denied(self, *args, **kwargs):
        raise PermissionError(13, "Permission denied", str(self))

    bad.write_text(SHORT)
    monkeypatch.setattr(Path, "read_text", denied)  # root reads everything: pretend not
    with pytest.raises(FileAccessError, match=r"cannot read the scenario file: Permission denied"):
        load_scenario(bad)
    with pytest.raises(FileAccessError) as err:
        read_text(bad, "rotor sidecar")
    assert isinstance(err.value, OSError) and err.value.errno == 13


def test_a_result_of_another_version_loads_with_a_warning(saved_result):
    with pytest.warns(AeroPinWarning, match=r"written by aero_pin 0\.0\.1; this is aero_pin"):
        result = SimResult.load(saved_result / "other_version.npz")
    assert result.complete


def test_runs_too_large_are_refused_before_anything_is_built():
    scenario = parse_scenario({"duration_s": 1e9}, "long", "long")
    spec = run_spec(scenario, "multibody", "nftsmc", "fto", load_robot())
    started = time.monotonic()
    with pytest.raises(RunTooLarge, match=r"duration_s = 1e\+09 s at control_rate_hz = 1000 Hz"):
        run(spec)
    assert time.monotonic() - started < 1.0
    assert LOG_MEMORY_LIMIT_BYTES == 4 * 2**30


def test_leaving_the_envelope_stops_the_run_as_diverged():
    tilted = parse_scenario(
        {"duration_s": 0.5, "initial": {"position": [0, 0, 0, 1.6, 0, 0]}}, "tilt", "tilt"
    )
    with pytest.raises(SimulationDiverged, match=r"the vehicle tilted 92 deg from upright") as err:
        run_scenario(tilted)
    partial = err.value.partial
    assert not partial.complete and partial.t_s.size == 1
    falling = parse_scenario(
        {"duration_s": 2.0, "fault": {"schedules": [{"kind": "constant", "rho": 0.0}]}},
        "fall",
        "fall",
    )
    with pytest.raises(SimulationDiverged, match=r"fell 1[01](\.\d+)? m below") as err:
        run_scenario(falling)
    assert err.value.partial.x[-1, 0, 2] > -(ENVELOPE_FALL_M + 1.5)


def test_finite_or_null():
    assert finite_or_null({"a": [1.0, float("nan")], "b": (float("inf"), 2), "c": None}) == {
        "a": [1.0, None],
        "b": [None, 2],
        "c": None,
    }


# --- concurrency, signals, a full disk, a read-only mount ---------------------------------


def _popen(args, cwd, **kwargs):
    return subprocess.Popen(
        [sys.executable, "-m", "aero_pin", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def _wait_for_temp(folder: Path, name: str, proc, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not list(folder.glob(f".{name}.tmp-*")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the command never started writing"
        time.sleep(0.02)


LONG = "duration_s = 600.0\n"
"""On the multibody plant (:data:`LONG_RUN`), long enough to be interrupted (tens of seconds
however fast the loop gets); the tests stop it within a second."""
LONG_RUN = ["simulate", "long.toml", "--plant", "multibody", "--out", "run"]


@pytest.fixture(scope="module")
def warm_kernels(tmp_path_factory):
    """A short multibody run in this process first, so the interrupted runs find the compiled
    kernels cached: what they test is a running simulation, not a first compile (which takes
    tens of seconds under load before the loop can act on a signal)."""
    folder = tmp_path_factory.mktemp("warm")
    (folder / "s.toml").write_text(SHORT)
    assert _main(folder, "simulate", "s.toml", "--plant", "multibody", "--out", "run") == (0, "")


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


def test_a_second_command_on_the_same_folder_is_refused(tmp_path, warm_kernels):
    (tmp_path / "long.toml").write_text(LONG)
    (tmp_path / "s.toml").write_text(SHORT)
    first = _popen(LONG_RUN, tmp_path)
    try:
        _wait_for_temp(tmp_path, "run", first)
        code, err = _main(tmp_path, "simulate", "s.toml", "--out", "run")
        assert code == 2
        assert re.fullmatch(
            rf"aero-pin simulate: error: --out run is being written by another aero-pin "
            rf"command \(pid {first.pid}\); wait for it to finish or choose another folder",
            err.strip(),
        ), err
        assert not (tmp_path / "run").exists()  # the second one wrote nothing
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=30)
    assert first.returncode == 143
    assert _hidden(tmp_path) == [] and not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    ("sig", "code", "ignored"),
    [(signal.SIGTERM, 143, False), (signal.SIGINT, 130, True)],
    ids=["sigterm", "sigint_inherited_ignored"],
)
def test_an_interrupted_run_leaves_the_previous_output(tmp_path, sig, code, ignored, warm_kernels):
    (tmp_path / "s.toml").write_text(SHORT)
    (tmp_path / "long.toml").write_text(LONG)
    assert _main(tmp_path, "simulate", "s.toml", "--out", "run") == (0, "")
    before = (tmp_path / "run" / MANIFEST).read_bytes()

    def ignore_sigint():
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    proc = _popen(
        LONG_RUN,
        tmp_path,
        preexec_fn=ignore_sigint if ignored else None,
    )
    _wait_for_temp(tmp_path, "run", proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == code
    assert re.fullmatch(
        rf"aero-pin simulate: interrupted by {sig.name}; run left as it was", err.strip()
    ), err
    assert (tmp_path / "run" / MANIFEST).read_bytes() == before
    verify_folder(tmp_path / "run")
    assert _hidden(tmp_path) == []  # no temporary folder, no lock file


def test_a_killed_run_leaves_only_hidden_leftovers_the_next_run_clears(tmp_path, warm_kernels):
    (tmp_path / "long.toml").write_text(LONG)
    (tmp_path / "s.toml").write_text(SHORT)
    proc = _popen(LONG_RUN, tmp_path)
    _wait_for_temp(tmp_path, "run", proc)
    proc.kill()
    proc.communicate(timeout=30)
    leftovers = _hidden(tmp_path)
    assert ".run.lock" in leftovers and any(n.startswith(".run.tmp-") for n in leftovers)
    assert not (tmp_path / "run").exists()  # nothing that looks complete
    assert _main(tmp_path, "simulate", "s.toml", "--out", "run") == (0, "")
    assert _hidden(tmp_path) == []
    assert verify_folder(tmp_path / "run")["complete"] is True


def _mount_tmpfs(folder: Path, options: str) -> None:
    folder.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root; this test runs as another user")
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({done.stderr.strip() or done.returncode})")


@pytest.fixture
def mounts():
    made: list[Path] = []
    yield made
    for folder in reversed(made):
        subprocess.run(["umount", "-l", str(folder)], capture_output=True)


def test_a_full_disk_leaves_the_previous_output(tmp_path, mounts):
    disk = tmp_path / "disk"
    _mount_tmpfs(disk, "size=64k")
    mounts.append(disk)
    (tmp_path / "s.toml").write_text(SHORT)
    assert _main(tmp_path, "simulate", "s.toml", "--out", "disk/run") == (0, "")
    before = (disk / "run" / MANIFEST).read_bytes()
    code, err = _main(tmp_path, "simulate", "s.toml", "--out", "disk/run")
    assert code == 2
    assert re.fullmatch(
        r"aero-pin simulate: error: disk/run/\S+: cannot write: No space left on device; "
        r"disk/run left as it was",
        err.strip(),
    ), err
    assert (disk / "run" / MANIFEST).read_bytes() == before
    verify_folder(disk / "run")
    assert _hidden(disk) == []


def test_a_read_only_mount_is_refused_before_the_run(tmp_path, mounts):
    ro = tmp_path / "ro"
    _mount_tmpfs(ro, "size=1m")
    mounts.append(ro)
    _previous_output(ro)
    done = subprocess.run(["mount", "-o", "remount,ro", str(ro)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot remount the tmpfs read-only ({done.stderr.strip()})")
    (tmp_path / "s.toml").write_text(SHORT)
    for out in ("ro/run", "ro/new"):
        code, err = _main(tmp_path, "simulate", "s.toml", "--out", out)
        assert code == 2
        assert re.fullmatch(
            rf"aero-pin simulate: error: --out {out}: cannot create its lock file beside it: "
            rf"Read-only file system",
            err.strip(),
        ), err
    assert sorted(p.name for p in ro.iterdir()) == ["run"]


def test_a_signal_inside_a_compiled_callback_is_an_interrupt_not_a_bug(capsys):
    """A handler that raises inside a Python callback of compiled code (numba unpickling a
    constant) reaches the command as a SystemError caused by the interrupt."""
    import argparse

    from aero_pin.cli import Command, run_command
    from aero_pin.exceptions import Interrupted

    def run(args):
        try:
            raise Interrupted(signal.SIGTERM)
        except Interrupted as exc:
            raise SystemError("CPUDispatcher returned a result with an exception set") from exc

    command = Command("probe", "probe", lambda parser: None, run)
    assert run_command(command, argparse.Namespace(), []) == 128 + signal.SIGTERM
    assert capsys.readouterr().err.strip() == "aero-pin probe: interrupted by SIGTERM"
    from aero_pin import interrupts

    interrupts.raise_if_received()  # forgotten once the command is over


def test_a_signal_whose_exception_was_lost_still_stops_the_command(capsys):
    """Compiled code may drop the handler's exception; the recorded signal stops the command
    at the next check (here: when it returns), with nothing printed from a ``__del__``."""
    import argparse

    from aero_pin.cli import Command, run_command

    class Finalised:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGTERM)  # the handler raises inside __del__

    def run(args):
        Finalised()  # collected at once: the exception is unraisable, then lost
        return 0

    command = Command("probe", "probe", lambda parser: None, run)
    assert run_command(command, argparse.Namespace(), []) == 128 + signal.SIGTERM
    assert capsys.readouterr().err.strip() == "aero-pin probe: interrupted by SIGTERM"
    from aero_pin import interrupts

    interrupts.raise_if_received()  # forgotten once the command is over


def test_an_interrupt_inside_an_in_process_sweep_point_is_not_recorded_as_its_failure(
    monkeypatch,
):
    """Ctrl-C while a point computes (wrapped by compiled code as SystemError) stops the sweep;
    the point is not stored as failed, so a rerun computes it. Any other error is recorded."""
    from aero_pin.exceptions import Interrupted
    from aero_pin.sweep import points

    def interrupted(task):
        try:
            raise Interrupted(signal.SIGINT)
        except Interrupted as exc:
            raise SystemError("returned a result with an exception set") from exc

    task = types.SimpleNamespace(key="k", values={"seed": 0})
    monkeypatch.setattr(points, "_measure", interrupted)
    with pytest.raises(SystemError) as caught:
        points.compute_point(task)
    assert isinstance(caught.value.__cause__, Interrupted)

    def broken(task):
        raise SystemError("a real bug")

    monkeypatch.setattr(points, "_measure", broken)
    record = points.compute_point(task)
    assert record["status"] == "failed" and "a real bug" in record["reason"]
