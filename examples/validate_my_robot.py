"""Put aero_pin's model checks in your own pytest suite.

Copy this file into your tests, point MY_URDF and MY_ROTORS at your robot (or set the
environment variables AERO_PIN_URDF / AERO_PIN_ROTORS), and run ``pytest``. Each ``assert_*``
call fails with one sentence naming the link, joint or rotor at fault, and returns the
``CheckResult`` (residual, tolerance, details) when it passes. As shipped, it checks the
toolkit's default hexarotor, whose URDF and sidecar the installed package writes (so the
file runs wherever it is copied).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

from aero_pin import load_robot
from aero_pin.testing import (
    assert_aba_vs_crba,
    assert_centroidal_balance,
    assert_hover_within_limits,
    assert_link_inertias,
    assert_link_masses,
    assert_reaction_newton_euler,
    assert_sidecar_matches_urdf,
    assert_thrust_axes_up,
    assert_yaw_balance,
    assert_yaw_signs,
    check_single_rotor_loss,
)

MY_URDF = os.environ.get("AERO_PIN_URDF")  # your robot: a URDF path ...
MY_ROTORS = os.environ.get("AERO_PIN_ROTORS")  # ... and its rotor sidecar (.rotors.toml)


def robot_files(folder: Path) -> tuple[Path, Path]:
    """MY_URDF and MY_ROTORS, or the default hexarotor's files written into ``folder`` by
    the installed package (the same as the repository's ``urdf/aero_pin_hexarotor.*``)."""
    if MY_URDF is not None:
        urdf = Path(MY_URDF)
        return urdf, Path(MY_ROTORS) if MY_ROTORS else urdf.with_suffix(".rotors.toml")
    from aero_pin.robot.urdf_generator import write_robot_files

    return write_robot_files(folder)


def load_my_robot():
    """The robot under test (checked against its sidecar first, so a mismatch is named)."""
    with tempfile.TemporaryDirectory() as folder:
        urdf, rotors = robot_files(Path(folder))
        assert_sidecar_matches_urdf(urdf, rotors)
        return load_robot(urdf, rotors)


@pytest.fixture(scope="module")
def robot():
    return load_my_robot()


def test_inertials_are_physical(robot):
    assert_link_masses(robot)
    assert_link_inertias(robot)


def test_rotors_are_consistent(robot):
    assert_thrust_axes_up(robot)
    assert_yaw_signs(robot)
    assert_yaw_balance(robot)


def test_it_hovers_with_headroom(robot):
    result = assert_hover_within_limits(robot, min_margin=0.3)  # keep 30 % of the range free
    print(result.message)


def test_coupling_is_consistent(robot):
    for check in (assert_reaction_newton_euler, assert_centroidal_balance, assert_aba_vs_crba):
        assert check(robot, seed=1).residual < 1e-10


def test_report_single_rotor_losses(robot):
    """Informational by default; pass max_fatal_losses=0 to demand fault tolerance."""
    print(check_single_rotor_loss(robot).message)
