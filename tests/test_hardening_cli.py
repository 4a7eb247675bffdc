"""Hostile input at the command line, end to end: every failure a user can cause is one line
with the package's own message, a known exit status and a known state on disk.

Each command-line case asserts the exit status, the exact one-line message (a pattern
matched against the whole line) and what is left on disk. Those marked ``process`` run as
subprocesses (``tests.conftest.run_cli``), all started at once by one fixture; the others
call ``aero_pin.cli.main`` in this process (``tests.conftest.cli_main``: the same code path,
without the second of start-up each process costs), so that the suite stays fast. The groups:
``--out`` folders, inputs that cannot be read, models no body can have, sizes refused before
the run, runs that fail physically, ``view --html``.
"""

from __future__ import annotations

import json
import re
from concurrent.futures import ThreadPoolExecutor

import pytest

from aero_pin import __version__
from aero_pin.cli import main
from aero_pin.robot import generate_sidecar
from aero_pin.sim import SimResult
from tests.conftest import cli_main, run_cli
from tests.hardening_cases import (
    AIRFRAME_MASS,
    ARM_MASS,
    FALL,
    HUGE,
    RESULTS,
    SIM,
    SIM_FILES,
    TOO_LONG,
    Case,
    _edit_once,
    _file,
    _folder,
    _link,
    _not_file,
    _previous_output,
    _refused,
    _results,
    _robot_files,
    _short,
    _with,
    kept,
    only,
)
from tests.test_hardening_api import API_CASES

# The module's fixtures are computed once: the module runs on one xdist worker.
pytestmark = pytest.mark.xdist_group("hardening_cli")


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
