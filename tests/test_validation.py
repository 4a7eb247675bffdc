"""``aero_pin.testing`` and ``aero-pin validate``: every check passes on the default robot and
on Borinot with the residuals quoted, and fails, naming the culprit, on models broken on
purpose (variants of the shipped URDF and sidecar)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from aero_pin import load_borinot, load_robot
from aero_pin.cli import main
from aero_pin.exceptions import NonPhysicalModelError, RobotModelError
from aero_pin.testing import (
    CHECK_NAMES,
    assert_hover_within_limits,
    assert_link_inertias,
    assert_link_masses,
    assert_sidecar_matches_urdf,
    assert_thrust_axes_up,
    assert_yaw_balance,
    assert_yaw_signs,
    check_hover_within_limits,
    check_sidecar_matches_urdf,
    check_single_rotor_loss,
    run_checks,
    sidecar_estimates,
    validate,
)
from aero_pin.testing.command import EXIT_CHECK_FAILED
from tests.conftest import run_cli

REPO = Path(__file__).resolve().parent.parent
URDF = REPO / "urdf/aero_pin_hexarotor.urdf"
ROTORS = REPO / "urdf/aero_pin_hexarotor.rotors.toml"

EXACT = {  # checks whose maths is exact: measured residuals are 1e-15 .. 2e-13
    "allocation_matches_rotor_frames": 1e-12,
    "reaction_newton_euler": 1e-12,
    "airframe_newton_euler": 1e-12,
    "centroidal_balance": 1e-12,
    "aba_vs_crba": 1e-12,
    "yaw_balance": 1e-15,
    "link_inertias": 1e-15,
    "mdot_2c_skew": 1e-9,  # central differences at h = 1e-6: 6e-11 (default), 2e-11 (Borinot)
    "momentum_conservation": 1e-10,  # RK4 at 2 ms: 7e-12 (default), 3e-12 (Borinot)
}


ON_ONE_WORKER = pytest.mark.xdist_group("validation")
"""The tests of the :func:`results` fixture run on one xdist worker, so the checks run once."""


@pytest.fixture(scope="module")
def results():
    """Every check on both robots, by robot then check name."""
    return {
        name: {r.name: r for r in run_checks(robot)}
        for name, robot in (("default", load_robot()), ("borinot", load_borinot()))
    }


@ON_ONE_WORKER
@pytest.mark.parametrize("which", ["default", "borinot"])
def test_every_check_passes_with_small_residuals(results, which):
    by_name = results[which]
    assert tuple(by_name) == CHECK_NAMES
    for name, result in by_name.items():
        assert result.passed, f"{which} {name}: {result.message}"
        assert result.residual <= result.tolerance
        assert result.culprits == ()
        if name in EXACT:
            assert result.residual <= EXACT[name], (which, name, result.residual)
    assert by_name["momentum_conservation"].details["airframe_rotation_rad"] > 1e-2  # not vacuous
    assert by_name["mdot_2c_skew"].details["max_abs_N"] > 1.0  # M_dot - 2C itself is not zero
    rank = by_name["allocation_rank"].details
    assert (rank["rank"], rank["produces"], rank["cannot_produce"]) == (
        4,
        ["fz", "tx", "ty", "tz"],
        ["fx", "fy"],
    )
    for count in ("sidecar_matches_urdf", "yaw_signs", "allocation_rank", "link_masses"):
        assert by_name[count].residual == 0.0
    assert by_name["thrust_axes_up"].residual == pytest.approx(0.0, abs=1e-12)  # level rotors


@ON_ONE_WORKER
def test_hover_margin_numbers(results):
    """Default: six equal thrusts m_T g / 6 = 6.811 N of 15 N. Borinot: 28.52 N over six
    20.70 N rotors; its offset arm needs unequal thrusts, so the load exceeds the mean share."""
    default = results["default"]["hover_within_limits"]
    assert default.residual == pytest.approx(4.17 * 9.8 / 6 / 15, abs=1e-9)
    assert default.details["margin"] == pytest.approx(1 - 4.17 * 9.8 / 90, abs=1e-9)
    borinot = results["borinot"]["hover_within_limits"]
    weight = (2.647 + 0.14853845 + 0.115) * 9.8
    assert sum(borinot.details["thrusts_n"].values()) == pytest.approx(weight, abs=1e-9)
    assert weight / 6 / 20.6991 < borinot.residual < 0.25
    strict = check_hover_within_limits(load_robot(), min_margin=0.6)
    assert not strict.passed and "too little margin" in strict.message


@ON_ONE_WORKER
def test_single_rotor_loss_findings(results):
    """Alternating spins: with any rotor gone, hover forces the opposite rotor to thrust 0 (the
    known result). Borinot's offset arm needs a small hover torque, which leaves hover with
    attitude control after losing rotor 2, 4 or 6, by under 4 % of the thrust range."""
    default = results["default"]["single_rotor_loss"]
    assert default.residual == 6 and default.passed  # reported, not required
    for k in range(1, 7):
        entry = default.details["per_rotor"][f"rotor_{k}"]
        assert entry["pinned"] == [f"rotor_{(k + 2) % 6 + 1} at thrust_min"]
        assert entry["interior_margin"] == pytest.approx(0.0, abs=1e-9)
    borinot = results["borinot"]["single_rotor_loss"]
    assert borinot.details["fatal"] == ["rotor_1", "rotor_3", "rotor_5"]
    for name in ("rotor_2", "rotor_4", "rotor_6"):
        assert 0.01 < borinot.details["per_rotor"][name]["interior_margin"] < 0.04
    required = check_single_rotor_loss(load_robot(), max_fatal_losses=0)
    assert not required.passed and required.culprits == tuple(f"rotor_{k}" for k in range(1, 7))


# --- models broken on purpose ------------------------------------------------------------


def _nth(text: str, old: str, new: str, n: int) -> str:
    """Replace the n-th (1-based) occurrence of ``old``."""
    i = -1
    for _ in range(n):
        i = text.index(old, i + 1)
    return text[:i] + new + text[i + len(old) :]


ROTOR_3_ORIGIN = '<origin xyz="0.17999999999999974 -0.311769145362398 0.0" rpy="0 0 0"/>'
BROKEN = {
    "spin_flipped": (None, lambda t: _nth(t, "spin = 1\n", "spin = -1\n", 2)),  # rotor_3
    "axis_down": (
        lambda u: u.replace(
            ROTOR_3_ORIGIN, ROTOR_3_ORIGIN.replace("0 0 0", "3.141592653589793 0 0")
        ),
        None,
    ),
    "triangle": (lambda u: u.replace('izz="0.15"', 'izz="0.9"'), None),
    "negative_mass": (
        lambda u: u.replace('<mass value="0.16"/>', '<mass value="-0.16"/>', 1),
        None,
    ),
    "missing_frame": (lambda u: u.replace('"rotor_3"', '"rotor_3_mount"'), None),
    "weak_rotors": (None, lambda t: t.replace("thrust_max_n = 15.0", "thrust_max_n = 6.0")),
}


def broken_files(tmp_path: Path, kind: str) -> tuple[Path, Path]:
    edit_urdf, edit_rotors = BROKEN[kind]
    urdf, rotors = URDF.read_text(), ROTORS.read_text()
    for edit, attr in ((edit_urdf, "urdf"), (edit_rotors, "rotors")):
        if edit is not None:
            before = urdf if attr == "urdf" else rotors
            after = edit(before)
            assert after != before, kind
            urdf, rotors = (after, rotors) if attr == "urdf" else (urdf, after)
    (tmp_path / f"{kind}.urdf").write_text(urdf)
    (tmp_path / f"{kind}.rotors.toml").write_text(rotors)
    return tmp_path / f"{kind}.urdf", tmp_path / f"{kind}.rotors.toml"


def _failed(tmp_path, kind):
    report = validate(*broken_files(tmp_path, kind))
    return {r.name: r for r in report.failed}, report


def test_flipped_spin_fails_yaw_balance_naming_the_rotor(tmp_path):
    failed, _ = _failed(tmp_path, "spin_flipped")
    assert set(failed) == {"yaw_balance"}
    result = failed["yaw_balance"]
    assert result.culprits == ("rotor_3",)
    assert result.residual == pytest.approx(2 * 0.016, abs=1e-15)  # two spins now unbalanced
    robot = load_robot(*broken_files(tmp_path, "spin_flipped"))
    with pytest.raises(AssertionError, match="rotor_3 spins -1 like both its neighbours"):
        assert_yaw_balance(robot)
    assert_yaw_signs(robot)  # the rotor itself is consistent with its (wrong) spin


def test_upside_down_axis_fails_axis_and_yaw_sign_checks(tmp_path):
    failed, _ = _failed(tmp_path, "axis_down")
    assert {"thrust_axes_up", "yaw_signs", "yaw_balance"} <= set(failed)
    assert all(failed[n].culprits == ("rotor_3",) for n in ("thrust_axes_up", "yaw_signs"))
    assert failed["thrust_axes_up"].residual == pytest.approx(180.0)
    robot = load_robot(*broken_files(tmp_path, "axis_down"))
    with pytest.raises(AssertionError, match="'rotor_3' thrust axis points down"):
        assert_thrust_axes_up(robot)
    with pytest.raises(AssertionError, match=r"'rotor_3' \(spin \+1\) yaws the airframe by -0.016"):
        assert_yaw_signs(robot)


def test_triangle_inequality_violation_names_the_link(tmp_path):
    failed, _ = _failed(tmp_path, "triangle")
    assert set(failed) == {"link_inertias"}
    result = failed["link_inertias"]
    assert result.culprits == ("base_link",)
    assert result.residual == pytest.approx((0.9 - 0.58) / 1.48, abs=1e-12)
    with pytest.raises(NonPhysicalModelError, match=r"'base_link' .*triangle inequality"):
        load_robot(*broken_files(tmp_path, "triangle"))  # the loader refuses it
    robot = load_robot(*broken_files(tmp_path, "triangle"), check_physical=False)
    with pytest.raises(AssertionError, match=r"'base_link' .*0\.9 > 0\.29 \+ 0\.29"):
        assert_link_inertias(robot)


def test_negative_mass_names_the_link_and_blames_the_dynamics_on_it(tmp_path):
    failed, _ = _failed(tmp_path, "negative_mass")
    assert failed["link_masses"].culprits == ("arm_link_1",)
    assert failed["link_masses"].residual == pytest.approx(0.16)
    for name, result in failed.items():  # the dynamics checks that break say why
        if name != "link_masses":
            assert "arm_link_1" in result.culprits and "not physical" in result.message, name
    with pytest.raises(NonPhysicalModelError, match="link 'arm_link_1' has mass -0.16 kg"):
        load_robot(*broken_files(tmp_path, "negative_mass"))  # the loader refuses it
    robot = load_robot(*broken_files(tmp_path, "negative_mass"), check_physical=False)
    with pytest.raises(AssertionError, match="link 'arm_link_1' has mass -0.16 kg"):
        assert_link_masses(robot)


def test_rotor_frame_missing_from_the_urdf(tmp_path):
    urdf, rotors = broken_files(tmp_path, "missing_frame")
    result = check_sidecar_matches_urdf(urdf, rotors)
    assert not result.passed and result.culprits == ("rotor_3",)
    with pytest.raises(AssertionError, match="frame 'rotor_3' named in the sidecar is missing"):
        assert_sidecar_matches_urdf(urdf, rotors)
    with pytest.raises(RobotModelError, match="'rotor_3', which the URDF lacks"):
        load_robot(urdf, rotors)
    report = validate(urdf, rotors)
    assert [r.name for r in report.failed] == ["sidecar_matches_urdf"]
    assert report.not_run == CHECK_NAMES[1:]


def test_thrust_limits_below_hover(tmp_path):
    failed, _ = _failed(tmp_path, "weak_rotors")
    assert set(failed) == {"hover_within_limits"}
    result = failed["hover_within_limits"]
    assert result.culprits == tuple(f"rotor_{k}" for k in range(1, 7))
    assert result.residual == pytest.approx(4.17 * 9.8 / 36, abs=1e-9)  # 6.81 N of 6 N
    robot = load_robot(*broken_files(tmp_path, "weak_rotors"))
    with pytest.raises(AssertionError, match=r"need 6.81 N > thrust_max_n 6 N"):
        assert_hover_within_limits(robot)


# --- estimates, the command, the example --------------------------------------------------


def test_sidecar_estimates_are_found_in_comments(tmp_path):
    (borinot,) = sidecar_estimates(REPO / "aero_pin/data/borinot_flying_arm_2.rotors.toml")
    assert borinot.key == "yaw_moment_coeff_m" and "not measured on Borinot" in borinot.note
    assert "hover_within_limits" in borinot.checks
    assert sidecar_estimates(ROTORS) == ()
    mine = tmp_path / "m.rotors.toml"
    mine.write_text(
        ROTORS.read_text().replace("thrust_max_n = 15.0", "thrust_max_n = 15.0  # guess", 1)
    )
    assert [e.key for e in sidecar_estimates(mine)] == ["thrust_max_n"]


def _cli(capsys, *args):
    code = main(["validate", *map(str, args)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_cli_writes_the_table_and_exits_0_on_borinot(tmp_path, capsys):
    code, out, err = _cli(capsys, "--robot", "borinot", "--out", tmp_path / "b")
    assert code == 0, err
    doc = json.loads((tmp_path / "b/validation.json").read_text())
    assert doc["passed"] and doc["n_checks"] == len(CHECK_NAMES) and doc["failed"] == []
    assert doc["estimates"][0]["key"] == "yaw_moment_coeff_m"
    assert "no verdict changes" in doc["estimates"][0]["sensitivity"]
    md = (tmp_path / "b/validation.md").read_text()
    assert "| yaw_balance (uses an estimate) | pass |" in md and "treat it as an estimate" in md
    assert "all 16 checks pass" in out and err == ""


def test_cli_exits_4_with_one_stderr_line_per_failed_check(tmp_path, capsys):
    for kind, expected in (("axis_down", None), ("missing_frame", ["sidecar_matches_urdf"])):
        urdf, rotors = broken_files(tmp_path, kind)
        code, _, err = _cli(capsys, "--urdf", urdf, "--rotors", rotors, "--out", tmp_path / kind)
        assert code == EXIT_CHECK_FAILED == 4
        doc = json.loads((tmp_path / kind / "validation.json").read_text())
        fails = [line for line in err.splitlines() if " FAIL " in line]
        assert [line.split()[3].rstrip(":") for line in fails] == doc["failed"]
        assert all("rotor_3" in line for line in fails)
        if expected:
            assert doc["failed"] == expected and doc["not_run"]
    assert "| **FAIL** |" in (tmp_path / "axis_down/validation.md").read_text()


def test_cli_bad_input_is_a_one_line_error_with_status_2(tmp_path, capsys):
    code, _, err = _cli(capsys, "--urdf", tmp_path / "nope.urdf", "--out", tmp_path / "o")
    assert code == 2 and err.count("\n") == 1 and "URDF not found" in err
    urdf, rotors = broken_files(tmp_path, "spin_flipped")
    rotors.write_text("robot = [")
    code, _, err = _cli(capsys, "--urdf", urdf, "--rotors", rotors, "--out", tmp_path / "o")
    assert code == 2 and err.count("\n") == 1 and "not valid TOML" in err
    assert not (tmp_path / "o").exists()


def test_installed_command_runs_on_the_default_robot(tmp_path):
    result = run_cli("validate", "--out", tmp_path / "out", timeout=120)
    assert result.returncode == 0, result.stderr
    doc = json.loads((tmp_path / "out/validation.json").read_text())
    assert doc["robot"] == "aero_pin_hexarotor" and doc["passed"]
    residuals = {c["name"]: c["residual"] for c in doc["checks"]}
    assert residuals["centroidal_balance"] < 1e-12


def test_the_example_suite_passes():
    path = REPO / "examples/validate_my_robot.py"
    spec = importlib.util.spec_from_file_location("validate_my_robot", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    tests = [getattr(module, n) for n in dir(module) if n.startswith("test_")]
    assert len(tests) >= 3
    robot = module.load_my_robot()
    for test in tests:
        test(robot)
    assert np.isfinite(check_hover_within_limits(robot).residual)
