"""Trust boundaries that a single command case cannot show: two sweeps on one folder, a sweep
resumed over a corrupt or linked point file, Ctrl-C while a command is still importing, what a
replay page holds, and the Python side of the import opt-in (docs/trust.md)."""

from __future__ import annotations

import dataclasses
import os
import re
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

from aero_pin.control import Controller
from aero_pin.exceptions import AeroPinWarning, ConfigError, ImportRefused
from aero_pin.observers import LinearDOB, Observer
from aero_pin.outdir import folder_lock
from aero_pin.scenarios import parse_scenario
from aero_pin.sim import RunSpec, run, run_spec
from aero_pin.sim.components import check_part_protocol, module_allowed
from aero_pin.sim.parallel import run_spec_text
from aero_pin.sweep.store import LOCK
from tests import hostile_files as h
from tests.conftest import cli_main

pytestmark = pytest.mark.xdist_group("hostile-processes")

SWEEP = """format = "aero_pin.sweep/1"
[base]
plants = ["paper"]
[set]
"scenario.duration_s" = 0.05
[[axes]]
name = "seed"
values = [1, 2]
"""
SWEEP_ARGS = ("sweep", "sw.toml", "--out", "sw", "--workers", "0", "--no-progress")


@dataclasses.dataclass(frozen=True)
class QuarterDOB(LinearDOB):
    """A user's observer: the linear DOB's estimate, quartered."""

    name = "quarter-dob"

    def step(self, state, x2, u_prev, f, g, timing):
        state, gamma_hat = super().step(state, x2, u_prev, f, g, timing)
        return state, 0.25 * gamma_hat


MODULE = __name__.rpartition(".")[2]


@pytest.fixture(scope="module")
def short():
    return parse_scenario({"duration_s": 0.05}, "short", "short")


# --- sweeps: one at a time on a folder, untrusted points recomputed ----------------------


def test_a_second_sweep_on_a_locked_folder_is_refused_naming_the_holder(tmp_path, capfd):
    (tmp_path / "sw.toml").write_text(SWEEP)
    (tmp_path / "sw").mkdir()
    with folder_lock(tmp_path / "sw" / LOCK, "sw"):
        before = h.listing(tmp_path)
        done = cli_main(*SWEEP_ARGS, cwd=tmp_path, capture=capfd)
        assert h.listing(tmp_path) == before  # it computed and wrote nothing
    assert done.returncode == 2
    assert re.fullmatch(
        rf"aero-pin sweep: error: --out \S*sw is being written by another aero-pin command "
        rf"\(pid {os.getpid()}\); wait for it to finish or choose another folder",
        done.stderr.strip(),
    ), done.stderr
    assert not (tmp_path / "sw" / LOCK).exists()  # the holder released it


def test_a_corrupt_or_linked_point_file_is_recomputed_and_reported(tmp_path, capfd):
    (tmp_path / "sw.toml").write_text(SWEEP)
    first = cli_main(*SWEEP_ARGS, cwd=tmp_path, capture=capfd)
    assert first.returncode == 0, first.stderr
    table = (tmp_path / "sw/sweep.csv").read_bytes()
    points = sorted((tmp_path / "sw/points").glob("*.json"))
    assert len(points) == 2
    points[0].write_text('{"format": "aero_pin.sweep-point/1", "values": NaN}\n')
    mine = tmp_path / "mine.json"
    mine.write_text("a user's file\n")
    points[1].unlink()
    points[1].symlink_to(mine)
    again = cli_main(*SWEEP_ARGS, cwd=tmp_path, capture=capfd)
    assert again.returncode == 0, again.stderr
    assert "recomputing 2 point file(s) not to be trusted: " in again.stderr, again.stderr
    assert f"{points[0].name}: unreadable (NonFiniteError)" in again.stderr
    assert f"{points[1].name}: a symbolic link, not a point record" in again.stderr
    assert mine.read_text() == "a user's file\n"  # the link was not written through
    assert not points[1].is_symlink()
    assert (tmp_path / "sw/sweep.csv").read_bytes() == table  # the same numbers again
    assert not (tmp_path / "sw" / LOCK).exists()


# --- signals --------------------------------------------------------------------------------


# not earlier: a signal inside the interpreter's own start-up (before aero_pin.cli has
# installed its handler) still gets Python's traceback, and on a loaded machine start-up
# can take a few tenths of a second
@pytest.mark.parametrize("delay_s", [0.8, 1.5])
def test_ctrl_c_while_a_command_imports_is_one_line_and_130(tmp_path, delay_s):
    """Whether it lands while the command's modules import (Python's default handler) or once
    the command runs (aero-pin's), Ctrl-C is one line and exit status 130."""
    (tmp_path / "s.toml").write_text("duration_s = 600.0\n")
    proc = subprocess.Popen(
        [sys.executable, "-m", "aero_pin", "simulate", "s.toml", "--plant", "multibody"]
        + ["--out", "run"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert re.fullmatch(r"aero-pin( simulate)?: interrupted.*", err.strip()), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


# --- what a page holds -----------------------------------------------------------------------


def test_a_refused_mesh_is_not_in_the_page_and_an_allowed_one_is(tmp_path, short):
    from aero_pin.robot import load_robot
    from aero_pin.viewer.page import write_page

    secret = tmp_path / "secret"
    secret.mkdir()
    stl = secret / "s.stl"
    _stl(stl, 4000)
    mesh = f'<visual><geometry><mesh filename="{stl}"/></geometry></visual>'
    h.robot(h.replace_once('<link name="base_link">', '<link name="base_link">' + mesh))(tmp_path)
    robot = load_robot(tmp_path / "r.urdf", tmp_path / "r.rotors.toml")
    result = run(run_spec(short, "multibody", robot=robot)).result
    (tmp_path / "elsewhere").mkdir()
    result.save(tmp_path / "elsewhere/result.npz")
    result.save(secret / "result.npz")
    with pytest.warns(AeroPinWarning, match=r"mesh 'base_link_0' would read .*s\.stl, outside"):
        refused = write_page(tmp_path / "elsewhere/result.npz", tmp_path / "refused.html")
    with warnings.catch_warnings():
        warnings.simplefilter("error", AeroPinWarning)
        allowed = write_page(secret / "result.npz", tmp_path / "allowed.html")
        given = write_page(tmp_path / "elsewhere/result.npz", tmp_path / "given.html", robot)
    mesh_b64 = 4 * stl.stat().st_size / 3  # the mesh travels base64-encoded
    assert allowed.stat().st_size - refused.stat().st_size > 0.9 * mesh_b64
    assert given.stat().st_size - refused.stat().st_size > 0.9 * mesh_b64  # the user's robot


def _stl(path, n: int) -> None:
    import struct

    with path.open("wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", n))
        for i in range(n):
            fh.write(struct.pack("<12fH", 0, 0, 1, i * 1e-4, 0, 0, 0.1, 0, 0, 0, 0.1, 0, 0))


# --- the import opt-in from Python ---------------------------------------------------------


def test_reading_a_spec_imports_nothing_and_building_needs_the_opt_in(tmp_path, monkeypatch, short):
    module = "canary_python_api"
    h.canary(module)(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    doc = run_spec(short).as_dict()
    doc["observer"] = {"name": "boom", "options": {"class": f"{module}:Boom", "fields": {}}}
    spec = RunSpec.from_dict(doc)
    with pytest.raises(ImportRefused, match=rf"pass --allow-import {module} \(Python: allow_"):
        spec.make_observer()
    assert module not in sys.modules and not (tmp_path / "imported").exists()
    allowed = RunSpec.from_dict(doc, allow_import=[module])
    assert allowed == spec and allowed.to_toml() == spec.to_toml()  # not part of the text
    with pytest.raises(ConfigError, match=r"'canary_python_api:Boom' is not a subclass of Obs"):
        allowed.make_observer()
    assert (tmp_path / "imported").exists() and not (tmp_path / "instantiated").exists()
    sys.modules.pop(module, None)


def test_a_user_part_from_python_is_allowed_its_module_and_travels_to_workers(short):
    spec = run_spec(short, "paper", "smc", QuarterDOB(bandwidth_rad_s=12.0))
    assert spec.allowed_imports == {MODULE}
    first = run(spec).result
    text = spec.to_toml()
    with pytest.raises(ImportRefused, match=f"--allow-import {MODULE}"):
        run_spec_text(text)  # a worker given only the text refuses it
    rerun, _ = run_spec_text(text, (MODULE,))  # what submit_specs sends with it
    assert rerun.equals(first) and np.array_equal(rerun.gamma_hat, first.gamma_hat)
    again = RunSpec.from_toml(text).allowing_import([MODULE.rpartition(".")[0] or MODULE])
    assert again.make_observer() == QuarterDOB(bandwidth_rad_s=12.0)


def test_the_part_protocol_is_checked_before_the_class_is_called():
    class NoName(Controller):
        name = ""

        def control(self, *args):
            return 0.0

    class Abstract(Controller):
        name = "abstract"

    class Plain(Observer):
        name = "plain"

        def __init__(self):
            raise AssertionError("called")

        def init_state(self, x2_0, f_0, g):
            return None

        def step(self, *args):
            return None

    cases = [
        (NoName, Controller, (), r"has no string 'name'"),
        (Abstract, Controller, (), r"does not implement control"),
        (Plain, Observer, ("gain",), r"is not a dataclass, so it takes no fields \['gain'\]"),
        (LinearDOB, Observer, ("gain",), r"has no field\(s\) \['gain'\]; its fields: "),
        (print, Controller, (), r"is not a subclass of Controller"),
    ]
    for obj, base, fields, message in cases:
        with pytest.raises(ConfigError, match=message):
            check_part_protocol(obj, base, "part 'x'", "m:X", fields)
    assert module_allowed("pkg.sub.mod", ["pkg"]) and not module_allowed("pkg2", ["pkg"])
    assert not module_allowed("os", []) and module_allowed("os", ["os"])


def test_help_states_the_exit_statuses_and_the_trust_model():
    for argv in (["--help"], ["simulate", "--help"], ["view", "--help"]):
        done = cli_main(*argv)
        assert done.returncode == 0
        text = " ".join(done.stdout.split())
        assert "exit status: 0 done; 1 a bug in aero-pin" in text
        assert "3 simulate diverged" in text and "130 / 143 interrupted" in text
        assert "--allow-import MODULE" in text
