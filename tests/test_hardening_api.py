"""Hostile input through the API: the package's own exceptions, each also the builtin that
fits, with its message (a pattern matched against the whole message); non-physical robots,
unreadable files, a result of another version, runs too large or leaving the envelope.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pytest

from aero_pin import load_robot
from aero_pin.arrays import QUATERNION_TOLERANCE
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
from aero_pin.scenarios import load_scenario, parse_scenario
from aero_pin.sim import SimResult
from aero_pin.sim.loop import ENVELOPE_FALL_M, LOG_MEMORY_LIMIT_BYTES
from aero_pin.sim.runner import run, run_scenario
from aero_pin.sim.spec import run_spec
from tests.hardening_cases import (
    AIRFRAME_MASS,
    ARM_MASS,
    SHORT,
    _edit_once,
    _robot_files,
)

# The module's fixtures are computed once: the module runs on one xdist worker.
pytestmark = pytest.mark.xdist_group("hardening_api")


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
