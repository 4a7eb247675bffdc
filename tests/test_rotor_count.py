"""Any number of rotors: generated layouts, the allocation against Pinocchio's point forces,
the rank check, faults sized per rotor, and a quadrotor and an octorotor flying paper-exp1."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from aero_pin.disturbances import FaultModel, StepEffectiveness
from aero_pin.disturbances.additive import FaultTarget
from aero_pin.disturbances.effectiveness import ConstantEffectiveness, ProductEffectiveness
from aero_pin.disturbances.targets import effectiveness_for
from aero_pin.exceptions import ConfigError, RobotModelError
from aero_pin.params import VehicleParams
from aero_pin.robot.loader import BASE_JOINT_ID, load_robot_from_text
from aero_pin.robot.sidecar import RotorSidecar, format_sidecar
from aero_pin.robot.source import SHIPPED_ROBOTS, resolve_robot
from aero_pin.robot.urdf_generator import default_sidecar, generate_urdf, robot_name
from aero_pin.timing import Timing

LAYOUTS = {
    "quadrotor": VehicleParams(rotor_count=4),
    "hexarotor": VehicleParams(),
    "octorotor": VehicleParams(rotor_count=8),
    "coaxial-octorotor": VehicleParams(rotor_count=8, coaxial=True),
    "x-quadrotor": VehicleParams(rotor_count=4, first_azimuth_rad=math.pi / 4),
}


def build(params: VehicleParams, sidecar: RotorSidecar | None = None):
    sidecar = sidecar or default_sidecar(params)
    return load_robot_from_text(generate_urdf(params), format_sidecar(sidecar))


@pytest.fixture(scope="module", params=sorted(LAYOUTS))
def layout(request):
    params = LAYOUTS[request.param]
    return params, build(params)


def test_the_generated_layouts_have_their_rotor_count_and_spins(layout):
    params, robot = layout
    assert robot.n_rotors == params.rotor_count == robot.allocation.shape[1]
    assert robot.name == robot_name(params)
    spins = robot.spins
    assert spins.sum() == 0  # balanced: equal thrusts give no yaw torque
    radii = np.linalg.norm(robot.rotor_positions_m[:, :2], axis=1)
    np.testing.assert_allclose(radii, params.rotor_radius_m, rtol=0, atol=1e-15)
    if params.coaxial:  # each bottom rotor under a top rotor, spinning the other way
        arms = params.rotor_count // 2
        top, bottom = robot.rotor_positions_m[:arms], robot.rotor_positions_m[arms:]
        np.testing.assert_allclose(top[:, :2], bottom[:, :2], atol=1e-15)
        np.testing.assert_allclose(top[:, 2] - bottom[:, 2], params.coaxial_spacing_m)
        np.testing.assert_array_equal(spins[:arms], -spins[arms:])


def test_hover_thrust_per_rotor_is_the_weight_over_the_rotor_count(layout):
    params, robot = layout
    weight = robot.total_mass_kg * robot.gravity_m_s2
    rows = robot.allocation[2:6]
    thrust = np.linalg.pinv(rows) @ np.array([weight, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(thrust, weight / params.rotor_count, rtol=1e-12)
    assert math.isclose(weight, params.total_mass_kg * params.gravity_m_s2, rel_tol=1e-12)


def _rotor_forces_at_the_base_joint(robot, q, thrust):
    """The rotors' point forces (thrust along each rotor frame's z, its reaction torque) as
    a spatial force in the base joint's frame, from Pinocchio's frame placements."""
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    k_m = robot.sidecar.yaw_moment_coeff_m
    total = pin.Force.Zero()
    base = data.oMi[BASE_JOINT_ID]
    for fid, spin, t in zip(robot.rotor_frame_ids, robot.spins, thrust, strict=True):
        local = pin.Force(np.array([0.0, 0.0, t]), np.array([0.0, 0.0, spin * k_m * t]))
        total += base.actInv(data.oMf[fid]).act(local)
    return total


def test_the_allocation_equals_point_forces_at_the_rotor_frames_through_aba(layout):
    # The allocation (cross products about the airframe CoM, aero_pin.robot.allocation) moved
    # to the base joint, as a generalised force, against ABA with the rotors' point forces as
    # external forces on the base joint.
    _, robot = layout
    model = robot.model
    rng = np.random.default_rng(7)
    for _ in range(3):
        q = robot.configuration(
            position_m=rng.normal(size=3),
            quaternion_xyzw=pin.Quaternion(pin.SE3.Random().rotation).coeffs(),
            q_arm_rad=rng.uniform(-1.0, 1.0, robot.n_arm),
        )
        v = rng.normal(size=model.nv)
        thrust = rng.uniform(0.0, 15.0, robot.n_rotors)
        about_com = robot.allocation @ thrust
        force, torque_com = about_com[:3], about_com[3:]
        wrench_base = np.concatenate((force, torque_com + np.cross(robot.airframe_com_m, force)))
        tau = np.zeros(model.nv)
        tau[:6] = wrench_base
        by_allocation = pin.aba(model, model.createData(), q, v, tau)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        fext[BASE_JOINT_ID] = _rotor_forces_at_the_base_joint(robot, q, thrust)
        by_point_forces = pin.aba(model, model.createData(), q, v, np.zeros(model.nv), fext)
        np.testing.assert_allclose(by_allocation, by_point_forces, rtol=0, atol=1e-12)


def test_a_layout_without_independent_yaw_is_refused_naming_the_rank():
    params = VehicleParams(rotor_count=4, spins=(1, 1, 1, 1))
    with pytest.raises(RobotModelError, match="rank 3 on thrust and the three torques"):
        build(params)


def test_a_sidecar_with_three_rotors_is_refused_naming_the_rank():
    params = VehicleParams(rotor_count=4)
    three = dataclasses.replace(default_sidecar(params), rotors=default_sidecar(params).rotors[:3])
    with pytest.raises(RobotModelError, match="3 rotors' allocation has rank 3"):
        build(params, three)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"rotor_count": 3}, "integer >= 4"),
        ({"rotor_count": 7, "coaxial": True}, "coaxial rotors come in pairs"),
        ({"rotor_count": 4, "spins": (1, -1)}, "give 4 entries"),
    ],
)
def test_bad_rotor_layouts_are_refused(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        VehicleParams(**kwargs)


def test_the_shipped_generated_robots_load_by_name():
    for name in ("quadrotor", "octorotor", "coaxial-octorotor"):
        assert name in SHIPPED_ROBOTS
        robot = resolve_robot(name)
        assert robot.source == name
        assert robot.n_rotors in (4, 8)


TIMING = Timing(2.0, 1e-3)


def test_a_rotor_fault_lists_one_entry_per_rotor():
    rho = (1.0, 1.0, 0.4, 1.0, 1.0, 1.0, 1.0, 1.0)
    fault = FaultModel(StepEffectiveness(1.0, rho), acts_on="rotors")
    assert fault.schedule.entries == 8
    at = effectiveness_for(fault, FaultTarget.ROTORS, 8, TIMING, "multibody")
    np.testing.assert_array_equal(at(1.5), rho)
    np.testing.assert_array_equal(at(0.5), np.ones(8))
    with pytest.raises(ConfigError, match="lists 8 rotors but the multibody plant has 4"):
        effectiveness_for(fault, FaultTarget.ROTORS, 4, TIMING, "multibody")


def test_a_uniform_fault_converts_to_any_rotor_count():
    channels = FaultModel(StepEffectiveness(1.0, 0.9))  # the paper's 10 % on six channels
    for n in (4, 6, 8):
        at = effectiveness_for(channels, FaultTarget.ROTORS, n, TIMING, "multibody")
        np.testing.assert_array_equal(at(np.array([0.5, 1.5])), [[1.0] * n, [0.9] * n])


def test_a_fault_of_six_entries_that_differ_is_refused_on_a_quadrotor():
    fault = FaultModel(StepEffectiveness(1.0, (0.5, 1, 1, 1, 1, 1)), acts_on="rotors")
    with pytest.raises(ConfigError, match="give one number or 4 entries, one per rotor"):
        effectiveness_for(fault, FaultTarget.ROTORS, 4, TIMING, "multibody")


def test_schedules_of_different_entry_counts_do_not_multiply():
    with pytest.raises(ConfigError, match="the factors have 6 and 8 entries"):
        ProductEffectiveness((ConstantEffectiveness(0.9), ConstantEffectiveness((0.5,) * 8)))
    with pytest.raises(ConfigError, match="rho_after has 8, rho_before has 6"):
        StepEffectiveness(1.0, (0.5,) * 8, (1.0,) * 6)


def test_a_channel_fault_needs_six_entries():
    with pytest.raises(ConfigError, match="needs six entries"):
        FaultModel(StepEffectiveness(1.0, (0.5,) * 8), acts_on="channels")


@pytest.mark.parametrize("name", ("quadrotor", "octorotor"))
def test_a_quadrotor_and_an_octorotor_fly_paper_exp1_on_multibody(name):
    from aero_pin.scenarios import load_scenario
    from aero_pin.sim import run, run_spec

    robot = resolve_robot(name)
    scenario = load_scenario("paper-exp1")
    result = run(run_spec(scenario, "multibody", "nftsmc", "fto", robot=robot)).result
    assert result.complete
    final = result.x[-1, 0]
    np.testing.assert_allclose(final[:3], scenario.target(1)[0, :3], atol=0.01)  # [m]
    assert np.max(np.abs(result.x[:, 0, 3:5])) < 0.35  # roll and pitch stay small [rad]
    # hovering at the end, after the 10 % loss on every rotor and with the arm at rest at
    # q_f: the rotors carry the weight m_T g and cancel the weight's torque about the
    # airframe CoM, r x (0, 0, m_T g) with r the system CoM from the airframe's
    late = result.t_s > 15.0
    applied = result.extra["rotor_thrust_n"][late, 0]
    weight = robot.total_mass_kg * robot.gravity_m_s2
    np.testing.assert_allclose(applied.sum(axis=1).mean(), weight, rtol=0.01)
    q_end = robot.configuration(q_arm_rad=result.extra["q_arm_rad"][-1, 0])
    r = pin.centerOfMass(robot.model, robot.model.createData(), q_end) - robot.airframe_com_m
    torque = robot.allocation[3:6] @ applied.mean(axis=0)
    np.testing.assert_allclose(torque[:2], np.cross(r, [0.0, 0.0, weight])[:2], atol=0.02)
    np.testing.assert_array_equal(result.extra["rotor_effectiveness"][late, 0], 0.9)
