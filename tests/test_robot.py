"""The robot: generated URDF and sidecar, loading, rotor layout and allocation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from aero_pin import load_borinot
from aero_pin.params import VehicleParams
from aero_pin.robot import generate_sidecar, generate_urdf, paper_inputs, read_sidecar
from aero_pin.testing import assert_allocation_matches_rotor_frames, assert_yaw_balance

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize(
    "name, params",
    [
        ("aero_pin_hexarotor", None),
        ("aero_pin_quadrotor", VehicleParams(rotor_count=4)),
        ("aero_pin_octorotor", VehicleParams(rotor_count=8)),
        ("aero_pin_coaxial_8", VehicleParams(rotor_count=8, coaxial=True)),
    ],
)
def test_committed_urdf_and_sidecar_equal_the_generator(name, params):
    assert (REPO / f"urdf/{name}.urdf").read_text() == generate_urdf(params)
    assert (REPO / f"urdf/{name}.rotors.toml").read_text() == generate_sidecar(params)


def test_default_robot_has_table1_masses_and_inertia(robot):
    p = VehicleParams()
    assert robot.total_mass_kg == pytest.approx(4.17, abs=1e-12)
    assert robot.airframe_mass_kg == pytest.approx(3.85, abs=1e-12)
    np.testing.assert_allclose(np.diag(robot.airframe_inertia_kg_m2), p.inertia_kg_m2, atol=1e-15)
    np.testing.assert_allclose(robot.model.gravity.linear, [0, 0, -9.8])
    assert robot.model.nq == 9 and robot.model.nv == 8
    assert robot.arm_joint_names == ("arm_joint_1", "arm_joint_2")


def test_rotor_layout_matches_design_azimuths(robot):
    for k, (pos, axis) in enumerate(zip(robot.rotor_positions_m, robot.rotor_axes, strict=True)):
        azimuth = math.pi + k * math.pi / 3
        np.testing.assert_allclose(
            pos, [0.36 * math.cos(azimuth), 0.36 * math.sin(azimuth), 0], atol=1e-15
        )
        np.testing.assert_allclose(axis, [0, 0, 1], atol=1e-15)


def test_arm_geometry_in_the_model(robot):
    """q > 0 swings the tip towards -x; q = 0 hangs straight down from 0.10 m below the CoM."""
    data = robot.model.createData()
    tip = robot.model.getFrameId("arm_tip")
    pin.framesForwardKinematics(robot.model, data, robot.configuration())
    np.testing.assert_allclose(data.oMf[tip].translation, [0, 0, -0.5], atol=1e-15)
    pin.framesForwardKinematics(robot.model, data, robot.configuration(q_arm_rad=[0.3, 0.0]))
    assert data.oMf[tip].translation[0] == pytest.approx(-0.4 * math.sin(0.3), abs=1e-15)


def test_hover_thrust_is_total_weight_over_six(robot):
    """The wrench gravity puts on the system at rest, allocated by least norm, is m_T g / 6 each."""
    data = robot.model.createData()
    q = robot.configuration()
    zero = np.zeros(robot.model.nv)
    hold = pin.rnea(robot.model, data, q, zero, zero)[:6]
    rows = [2, 3, 4, 5]
    thrusts = np.linalg.pinv(robot.allocation[rows]) @ hold[rows]
    np.testing.assert_allclose(thrusts, 4.17 * 9.8 / 6, rtol=1e-12)
    np.testing.assert_allclose(robot.allocation @ thrusts, hold, atol=1e-12)


def test_allocation_reproduces_the_paper_formulas(robot, rng):
    arm, km = 0.36, 0.016
    for _ in range(20):
        T = rng.uniform(0, 15, 6)
        T1, T2, T3, T4, T5, T6 = T
        expected = [
            T.sum(),
            arm * math.sqrt(3) / 2 * (-T2 - T3 + T5 + T6),
            arm / 2 * (2 * T1 + T2 - T3 - 2 * T4 - T5 + T6),
            km * (T1 - T2 + T3 - T4 + T5 - T6),
        ]
        np.testing.assert_allclose(paper_inputs(robot.allocation, T), expected, atol=1e-12)


def test_allocation_equals_rotor_forces_applied_in_pinocchio(robot):
    """Thrusts as point forces at the rotor frames (plus reaction torques) through ABA give the
    same acceleration as the allocated body wrench applied at the airframe."""
    result = assert_allocation_matches_rotor_frames(robot, seed=20261213)
    assert result.residual < 1e-12


def test_borinot_loads_with_the_shipped_sidecar():
    robot = load_borinot()
    assert robot.model.nq == 9
    assert robot.arm_joint_names == ("flying_arm_2__j_bl_link1", "flying_arm_2__j_link1_link2")
    assert robot.total_mass_kg == pytest.approx(2.647 + 0.14853845 + 0.115, abs=1e-12)
    radii = np.linalg.norm(robot.rotor_positions_m[:, :2], axis=1)
    np.testing.assert_allclose(radii, 0.185, atol=1e-9)
    np.testing.assert_allclose(robot.airframe_com_m, [0.0, 0.00244, 0.0202])
    assert robot.visual_model.ngeoms >= 3
    # Equal thrusts give zero yaw torque (three rotors of each spin), pitch/roll by symmetry.
    assert assert_yaw_balance(robot).residual < 1e-12
    w = robot.allocation @ np.full(6, 5.0)
    assert w[2] == pytest.approx(30.0)


def test_sidecar_round_trips(tmp_path):
    path = tmp_path / "r.rotors.toml"
    path.write_text(generate_sidecar())
    sidecar = read_sidecar(path)
    assert [r.spin for r in sidecar.rotors] == [1, -1, 1, -1, 1, -1]
    assert sidecar.yaw_moment_coeff_m == 0.016
    assert all(r.thrust_max_n == 15.0 for r in sidecar.rotors)


def test_generator_variant_changes_the_model(tmp_path):
    from aero_pin import load_robot
    from aero_pin.params import ArmParams

    params = VehicleParams(arm=ArmParams(tip_mass_kg=0.5, link2_m=0.3))
    (tmp_path / "v.urdf").write_text(generate_urdf(params))
    (tmp_path / "v.rotors.toml").write_text(generate_sidecar(params))
    robot = load_robot(tmp_path / "v.urdf")
    assert robot.total_mass_kg == pytest.approx(3.85 + 0.16 + 0.5)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.configuration())
    tip = robot.model.getFrameId("arm_tip")
    assert data.oMf[tip].translation[2] == pytest.approx(-0.6)
