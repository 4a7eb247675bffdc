"""A point-mass payload at the arm's tip, on any robot: the mass matrix gains exactly
m J^T J (J the tip's translational Jacobian), the centre of mass moves by the lever rule, the
default robot's payload is its generator's heavier tip mass, and the tip is found (or asked
for) in the URDF's link tree."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from aero_pin.analysis.margins_report import margins_table
from aero_pin.exceptions import ConfigError, RobotModelError
from aero_pin.params import ArmParams, VehicleParams
from aero_pin.robot.arm_tip import arm_tip_link
from aero_pin.robot.hover_limit import hover_point, robot_hover_problem
from aero_pin.robot.loader import load_robot_from_text
from aero_pin.robot.payload import (
    PAYLOAD_LINK,
    payload_unavailable,
    robot_tip_link,
    tip_payload_urdf,
    with_tip_payload,
)
from aero_pin.robot.payload_limit import largest_payload, payload_limit, payload_wrenches
from aero_pin.robot.sidecar import format_sidecar, parse_sidecar
from aero_pin.robot.source import SHIPPED_ROBOTS, RobotSource, load_generated, robot_from_source
from aero_pin.robot.static_hover import hover_wrench
from aero_pin.sweep.factors import FACTORS
from aero_pin.sweep.margins import (
    MarginsOutcome,
    margins_document,
    margins_scenario,
    margins_spec,
    swing_poses,
)

TIPS = {
    "default": "arm_tip",
    "borinot": "flying_arm_2__ee",
    "hextilt": "flying_arm_5__gripper",
    "quadrotor": "arm_tip",
}
"""Each robot's end-effector link, read off its URDF by hand."""


def _configurations(model: pin.Model, n: int, seed: int) -> list[np.ndarray]:
    """``n`` configurations: a random base pose and arm angles in [-1.5, 1.5] rad."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = pin.neutral(model)
        q[:3] = rng.uniform(-1, 1, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = rng.uniform(-1.5, 1.5, model.nq - 7)
        out.append(q)
    return out


@pytest.fixture(scope="module", params=sorted(TIPS))
def loaded(request):
    """(name, robot, the robot with 0.8 kg at its tip)."""
    robot = SHIPPED_ROBOTS[request.param]()
    return request.param, robot, with_tip_payload(robot, 0.8)


def _models(robot, carrying):
    """``(model, data, loaded model, its data, the tip's frame id)``."""
    m0, m1 = robot.model, carrying.model
    return m0, m0.createData(), m1, m1.createData(), m0.getFrameId(robot_tip_link(robot))


def test_the_tip_is_the_arm_s_end_effector_link(loaded):
    name, robot, _ = loaded
    assert robot_tip_link(robot) == TIPS[name]


def test_the_mass_matrix_gains_m_jt_j_of_the_tip_point(loaded):
    """Kinetic energy of a point mass m at p: m |dp/dt|^2 / 2 with dp/dt = J v, so the mass
    matrix gains m J^T J, J the tip origin's translational Jacobian in world axes."""
    _, robot, carrying = loaded
    m0, d0, m1, d1, tip = _models(robot, carrying)
    for q in _configurations(m0, 4, seed=3):
        before = pin.crba(m0, d0, q).copy()
        after = pin.crba(m1, d1, q).copy()
        jac = pin.computeFrameJacobian(m0, d0, q, tip, pin.LOCAL_WORLD_ALIGNED)[:3]
        expected = 0.8 * jac.T @ jac
        upper = np.triu_indices(m0.nv)  # crba fills the upper triangle
        np.testing.assert_allclose(
            (after - before)[upper], expected[upper], rtol=0, atol=1e-12 * np.abs(before).max()
        )


def test_the_centre_of_mass_moves_by_the_lever_rule(loaded):
    _, robot, carrying = loaded
    assert carrying.total_mass_kg == pytest.approx(robot.total_mass_kg + 0.8, rel=1e-14)
    assert carrying.arm_mass_kg == pytest.approx(robot.arm_mass_kg + 0.8, rel=1e-14)
    m0, d0, m1, d1, tip = _models(robot, carrying)
    for q in _configurations(m0, 3, seed=5):
        com0 = pin.centerOfMass(m0, d0, q).copy()
        com1 = pin.centerOfMass(m1, d1, q).copy()
        pin.updateFramePlacements(m0, d0)
        p_tip = d0.oMf[tip].translation
        lever = (robot.total_mass_kg * com0 + 0.8 * p_tip) / (robot.total_mass_kg + 0.8)
        np.testing.assert_allclose(com1, lever, rtol=0, atol=1e-13)


def test_on_the_default_robot_it_is_the_generator_s_heavier_tip_mass():
    """A second construction: the generator writes the tip mass as a point mass at arm_tip."""
    params = VehicleParams()
    heavier = dataclasses.replace(
        params, arm=dataclasses.replace(params.arm, tip_mass_kg=ArmParams().tip_mass_kg + 1.3)
    )
    generated = load_generated(heavier, "generated")
    carrying = with_tip_payload(SHIPPED_ROBOTS["default"](), 1.3)
    m0, m1 = generated.model, carrying.model
    d0, d1 = m0.createData(), m1.createData()
    for q in _configurations(m0, 3, seed=7):
        v = np.random.default_rng(1).normal(size=m0.nv)
        np.testing.assert_allclose(
            pin.rnea(m1, d1, q, v, 0 * v), pin.rnea(m0, d0, q, v, 0 * v), rtol=1e-12, atol=1e-12
        )
        np.testing.assert_allclose(pin.crba(m1, d1, q), pin.crba(m0, d0, q), rtol=0, atol=1e-12)


def test_the_urdf_keeps_its_text_and_the_record_replays():
    robot = SHIPPED_ROBOTS["borinot"]()
    carrying = with_tip_payload(robot, 0.5)
    head, _, tail = robot.urdf_xml.rpartition("</robot>")
    assert carrying.urdf_xml.startswith(head) and carrying.urdf_xml.endswith("</robot>" + tail)
    assert carrying.source == "borinot + 0.5 kg at flying_arm_2__ee"
    replayed = robot_from_source(RobotSource.of(carrying))
    assert replayed.total_mass_kg == carrying.total_mass_kg
    assert len(replayed.visual_model.geometryObjects) == len(robot.visual_model.geometryObjects)
    twice = with_tip_payload(carrying, 0.25)  # a second payload gets a link of its own
    assert f'<link name="{PAYLOAD_LINK}_2">' in twice.urdf_xml
    assert twice.total_mass_kg == pytest.approx(robot.total_mass_kg + 0.75, rel=1e-14)
    assert with_tip_payload(robot, 0.0) is robot


def _two_leaves(robot):
    """The default robot's URDF with a second leaf link (a camera) on the last arm link."""
    camera = (
        '  <link name="camera"/>\n  <joint name="camera_joint" type="fixed">\n'
        '    <parent link="arm_link_2"/>\n    <child link="camera"/>\n'
        '    <origin xyz="0.05 0 -0.2" rpy="0 0 0"/>\n  </joint>\n'
    )
    return robot.urdf_xml.replace("</robot>", camera + "</robot>")


def test_an_arm_with_two_leaves_asks_for_its_tip_and_a_named_tip_is_used():
    robot = SHIPPED_ROBOTS["default"]()
    urdf = _two_leaves(robot)
    sidecar = format_sidecar(robot.sidecar)
    ambiguous = load_robot_from_text(urdf, sidecar)
    why = payload_unavailable(ambiguous)
    assert why is not None and "2 leaf links (arm_tip, camera)" in why
    assert 'arm_tip_link = "LINK"' in why
    with pytest.raises(RobotModelError, match="arm_tip_link"):
        with_tip_payload(ambiguous, 0.5)
    named = dataclasses.replace(robot.sidecar, arm_tip_link="camera")
    text = format_sidecar(named)
    assert parse_sidecar(text, "x") == named  # the key round-trips
    robot_named = load_robot_from_text(urdf, text)
    assert robot_tip_link(robot_named) == "camera"
    carrying = with_tip_payload(robot_named, 0.5)
    camera = robot_named.model.getFrameId("camera")
    data = robot_named.model.createData()
    q = _configurations(robot_named.model, 1, seed=2)[0]
    pin.framesForwardKinematics(robot_named.model, data, q)
    p = data.oMf[camera].translation
    com0 = pin.centerOfMass(robot_named.model, data, q).copy()
    com1 = pin.centerOfMass(carrying.model, carrying.model.createData(), q)
    mass = robot_named.total_mass_kg
    np.testing.assert_allclose(com1, (mass * com0 + 0.5 * p) / (mass + 0.5), atol=1e-13)


def test_a_named_tip_must_be_a_link_the_arm_carries():
    robot = SHIPPED_ROBOTS["default"]()
    for bad in ("rotor_1", "base_link", "no_such_link"):
        text = format_sidecar(dataclasses.replace(robot.sidecar, arm_tip_link=bad))
        with pytest.raises(RobotModelError, match=rf"arm_tip_link = '{bad}' is not a link the arm"):
            load_robot_from_text(robot.urdf_xml, text)
    with pytest.raises(RobotModelError, match=r"arm_tip_link = 3; need a link name"):
        parse_sidecar("arm_tip_link = 3\n" + format_sidecar(robot.sidecar), "x")


def test_no_arm_no_tip():
    assert arm_tip_link("<robot name='r'><link name='b'/></robot>", (), None, "r") is None
    with pytest.raises(RobotModelError, match="lists no arm joints"):
        arm_tip_link("<robot name='r'><link name='b'/></robot>", (), "b", "r")


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf"), "1", True])
def test_a_bad_mass_is_refused(bad):
    with pytest.raises(ConfigError, match=r"payload mass = .*; need a finite number >= 0 \[kg\]"):
        with_tip_payload(SHIPPED_ROBOTS["default"](), bad)


def test_tip_payload_urdf_refuses_an_unknown_link():
    with pytest.raises(ConfigError, match="no link 'nope' to carry the payload"):
        tip_payload_urdf(SHIPPED_ROBOTS["default"]().urdf_xml, "nope", 1.0)


@pytest.mark.parametrize("name", ["borinot", "hextilt", "octorotor"])
def test_the_margins_payload_factor_flies_any_robot_with_an_arm_tip(name):
    """The factor's case flies the robot with the payload at its tip; the study flies it."""
    robot = SHIPPED_ROBOTS[name]()
    payload = FACTORS["payload_mass_kg"]
    assert payload.available(robot) is None
    (case,) = payload.apply(margins_scenario(), robot, 0.6)
    assert case.robot is not None
    assert case.robot.total_mass_kg == pytest.approx(robot.total_mass_kg + 0.6, rel=1e-14)
    spec = margins_spec("margins", robot, factors=["payload_mass_kg"])
    assert spec.flown_factors()["payload_mass_kg"] is None


# -- the physical payload limit ---------------------------------------------------------------


def test_the_payload_wrench_is_linear_in_the_mass():
    robot = SHIPPED_ROBOTS["borinot"]()
    pose = (0.4, -0.7)
    w0, w1 = payload_wrenches(robot, pose)
    heavy = with_tip_payload(robot, 2.5)
    np.testing.assert_allclose(hover_wrench(heavy, pose), w0 + 2.5 * w1, rtol=0, atol=1e-12)
    assert w1[2] == pytest.approx(robot.gravity_m_s2, rel=1e-14)  # its weight, along body z


@pytest.mark.parametrize("name", ["default", "quadrotor", "octorotor"])
def test_upright_rotors_with_the_tip_under_the_centre_carry_the_spare_thrust(name):
    """Arm hanging straight down, its tip under the airframe's CoM: no moment, so the limit is
    the closed form sum(T_max) / g - m_T (the rotors all at full thrust)."""
    robot = SHIPPED_ROBOTS[name]()
    _, w1 = payload_wrenches(robot, None)
    np.testing.assert_allclose(w1[3:], 0.0, atol=1e-12)  # the tip is under the CoM
    _, hi = robot.thrust_limits_n
    spare = hi.sum() / robot.gravity_m_s2 - robot.total_mass_kg
    assert largest_payload(robot) == pytest.approx(spare, rel=1e-9)


@pytest.mark.parametrize("name", ["borinot", "hextilt", "default"])
def test_the_lp_limit_is_where_the_loaded_robot_s_interior_hover_ends(name):
    """A second algorithm: load the payload and ask hover_point for the most interior hover;
    its margin crosses zero at the LP's mass."""
    robot = SHIPPED_ROBOTS[name]()
    pose = np.linspace(0.5, -0.6, robot.n_arm)
    limit = largest_payload(robot, pose)
    assert limit is not None and limit > 0

    def margin(mass):
        loaded = with_tip_payload(robot, mass)
        return hover_point(robot_hover_problem(loaded, wrench=hover_wrench(loaded, pose))).margin

    assert margin(0.995 * limit) > 0 > margin(1.005 * limit)


def test_the_margins_document_states_the_vehicle_s_payload_limit():
    robot = SHIPPED_ROBOTS["borinot"]()
    spec = margins_spec("margins", robot, factors=["payload_mass_kg"], controllers=["smc + none"])
    document = margins_document(spec, MarginsOutcome())
    poses = swing_poses(spec.scenario, robot)
    motion = spec.scenario.arm_motion
    np.testing.assert_allclose(poses[0], motion.q0_rad, atol=1e-15)
    np.testing.assert_allclose(poses[-1], motion.qf_rad, atol=1e-15)
    expected = payload_limit(robot, list(poses))
    stated = document["physical"]["payload_mass_kg"]
    assert stated["static_hover_kg"] == expected.worst_kg == min(expected.per_pose_kg)
    assert stated["tip_link"] == "flying_arm_2__ee"
    cell = f"static hover up to {expected.worst_kg:.3g} kg over the swing"
    assert cell in margins_table(document)
