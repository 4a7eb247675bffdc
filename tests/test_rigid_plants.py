"""Rotorcraft plant basics and the rigid plants: virtual input, Euler kinematics, the rotor
model (limits, per-rotor faults), the true gamma against finite differences, the lumped
d_tau and noise as exact channel terms, the exact arm wrench, CF4's order, batches, factory."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from aero_pin.coupling import reaction_wrench
from aero_pin.coupling.arm_motion import CycloidMotion
from aero_pin.coupling.reaction import ArmReaction
from aero_pin.disturbances import (
    BoundedUniformNoise,
    ConstantEffectiveness,
    FaultModel,
    LumpedArmTerm,
    PaperFaultSchedule,
    StepEffectiveness,
)
from aero_pin.dynamics.attitude import Pose, quaternion_from_euler
from aero_pin.dynamics.cf4 import CommutatorFreeRK4
from aero_pin.exceptions import DimensionError, UnknownNameError
from aero_pin.params import VehicleParams
from aero_pin.plants import PaperPlant
from aero_pin.plants.factory import PLANT_NAMES, make_plant
from aero_pin.plants.multibody import MultibodyPlant
from aero_pin.plants.rigid import RigidExactPlant, RigidLumpedPlant, rigid_body_model
from aero_pin.plants.vehicle import VehiclePlant
from aero_pin.robot import load_borinot
from aero_pin.robot.virtual_input import virtual_input
from aero_pin.scenarios import load_scenario
from tests.conftest import random_state

P = VehicleParams()
G = P.gravity_m_s2
HOVER = np.full((1, 6), P.total_mass_kg * G / 6)


def rot_zyx(phi, theta, psi):
    """Rz(psi) Ry(theta) Rx(phi) by hand."""
    c, s = math.cos, math.sin
    rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
    ry = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
    rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_virtual_input_matches_a_hand_computation(robot):
    thrust = np.array([[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [6.8, 6.8, 6.8, 6.8, 6.8, 6.8]])
    rotations = np.stack([rot_zyx(0.1, -0.2, 0.3), np.eye(3)])
    u = virtual_input(thrust, rotations, robot.allocation)
    # hand: rotor k at azimuth 180 + 60 (k - 1) deg, l = 0.36, spins +-1, k_m = 0.016
    az = np.radians(180.0 + 60.0 * np.arange(6))
    x, y = 0.36 * np.cos(az), 0.36 * np.sin(az)
    spins = np.array([1, -1, 1, -1, 1, -1])
    for i in range(2):
        T = thrust[i]
        u_z = T.sum()
        np.testing.assert_allclose(u[i, :3], u_z * rotations[i][:, 2], atol=1e-12)
        np.testing.assert_allclose(u[i, 3:], [y @ T, -(x @ T), 0.016 * (spins @ T)], atol=1e-12)
    # paper eq. 6: U1 = (c_ph s_th c_ps + s_ph s_ps) U_z
    ph, th, ps = 0.1, -0.2, 0.3
    expected_u1 = (math.cos(ph) * math.sin(th) * math.cos(ps) + math.sin(ph) * math.sin(ps)) * 21.0
    assert u[0, 0] == pytest.approx(expected_u1, abs=1e-12)
    with pytest.raises(DimensionError, match=r"\(N, 6\)"):
        virtual_input(thrust[:, :4], rotations, robot.allocation)


def _euler_rates_after(dt, angles, rates, eta_dd, omega, omega_dot):
    """eta_dot a time dt later, moving the angles with eta_dd and omega with omega_dot."""
    eta = angles + dt * rates + 0.5 * dt * dt * eta_dd
    return np.asarray(Pose.from_euler(*eta).euler_rates(*(omega + dt * omega_dot)))


def test_pose_gives_known_zyx_angles_and_rates(rng):
    for _ in range(20):
        angles = rng.uniform([-3, -1.4, -3], [3, 1.4, 3])
        pose = Pose.from_euler(*angles)
        np.testing.assert_allclose(np.reshape(pose.R, (3, 3)), rot_zyx(*angles), atol=1e-14)
        np.testing.assert_allclose(pose.euler(), angles, atol=1e-12)
        rates = rng.normal(size=3)
        omega = pose.body_rates(*rates)
        np.testing.assert_allclose(pose.euler_rates(*omega), rates, atol=1e-12)
        # omega from the rotation's derivative: [w]x = R^T R_dot (finite differences)
        h = 1e-6
        r_dot = (rot_zyx(*(angles + h * rates)) - rot_zyx(*(angles - h * rates))) / (2 * h)
        skew = rot_zyx(*angles).T @ r_dot
        np.testing.assert_allclose(omega, [skew[2, 1], skew[0, 2], skew[1, 0]], atol=1e-8)
        # Euler accelerations: finite differences of eta_dot along a constant omega_dot
        omega_dot = rng.normal(size=3)
        eta_dd = np.asarray(pose.euler_accelerations(tuple(rates), tuple(omega_dot)))
        along = (angles, rates, eta_dd, np.asarray(omega), omega_dot)
        fd = (_euler_rates_after(h, *along) - _euler_rates_after(-h, *along)) / (2 * h)
        np.testing.assert_allclose(fd, eta_dd, atol=1e-6)
    # a known rotation: 90 deg yaw maps body x to world y
    quat = quaternion_from_euler(0.0, 0.0, math.pi / 2)
    np.testing.assert_allclose(quat, [0, 0, math.sqrt(0.5), math.sqrt(0.5)], atol=1e-15)
    assert Pose(*quat).to_world((1.0, 0.0, 0.0)) == pytest.approx((0.0, 1.0, 0.0), abs=1e-15)


@pytest.mark.parametrize("name", ["rigid-lumped", "rigid-exact", "multibody"])
def test_initial_state_round_trips_through_channels(robot, rng, name):
    plant = make_plant(name, load_scenario("paper-exp1"), [0], P, robot)
    x1 = rng.uniform(-1, 1, size=(3, 6)) * [1, 1, 1, 0.5, 0.5, 3]
    x2 = rng.normal(size=(3, 6))
    state = plant.initial_state(x1, x2)
    got1, got2 = plant.channels(state)
    np.testing.assert_allclose(got1, x1, atol=1e-12)
    np.testing.assert_allclose(got2, x2, atol=1e-12)


def test_cf4_rigid_body_is_fourth_order():
    """A tumbling asymmetric body (non-diagonal inertia) under a constant body wrench."""
    inertia = np.array([[0.3, 0.02, -0.01], [0.02, 0.2, 0.03], [-0.01, 0.03, 0.12]])
    model = rigid_body_model(2.0, inertia, 9.8, com_m=np.array([0.01, -0.02, 0.03]))
    data = model.createData()
    wrench = np.array([0.5, -0.3, 25.0, 0.05, -0.02, 0.01])
    q0 = pin.neutral(model)
    v0 = np.array([0.3, -0.2, 0.1, 2.0, -1.5, 3.0])

    def accel(j, q, v):
        return pin.aba(model, data, q, v, wrench)

    def run(n, t_end=0.4):
        cf4 = CommutatorFreeRK4(model, t_end / n)
        q, v = q0, v0
        for _ in range(n):
            q, v = cf4.step(q, v, accel)
        return q, v

    q_ref, v_ref = run(1600)
    errors = []
    for n in (20, 40, 80):
        q, v = run(n)
        errors.append(np.linalg.norm(pin.difference(model, q_ref, q)) + np.linalg.norm(v - v_ref))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(13 < r < 19 for r in ratios), (errors, ratios)


def test_applied_thrust_is_clipped_to_the_rotor_limits(robot):
    plant = RigidLumpedPlant(robot, P, duration_s=1.0)
    low, high = robot.thrust_limits_n
    command = np.array([[-3.0, 0.0, 7.0, 14.9, 15.0, 40.0]])
    state = plant.initial_state(np.zeros((1, 6)), np.zeros((1, 6)))
    applied = plant.log_extra(state, 0, command)["rotor_thrust_n"]
    np.testing.assert_array_equal(applied, np.clip(command, low, high))
    assert applied.max() == 15.0 and applied.min() == 0.0
    # the dynamics see the clipped thrusts: same gamma as commanding them directly
    clipped = np.clip(command, low, high)
    g_cmd = plant.true_gamma(state, 0, command)
    g_clip = plant.true_gamma(state, 0, clipped)
    gain = plant.nominal.input_gain
    rotation = plant.rotations(state)
    shift = gain * (
        virtual_input(command, rotation, robot.allocation)
        - virtual_input(clipped, rotation, robot.allocation)
    )
    np.testing.assert_allclose(g_cmd + shift, g_clip, atol=1e-12)


@pytest.mark.parametrize("cls", [RigidLumpedPlant, RigidExactPlant, MultibodyPlant])
def test_same_per_rotor_fault_on_every_rotor_is_a_channel_fault(robot, cls):
    """rho = 0.9 on all six rotors scales U_z and the torques by 0.9: the faulted plant under
    T equals the healthy plant under 0.9 T."""
    rho = 0.9
    fault = FaultModel(ConstantEffectiveness(rho), acts_on="rotors")
    faulted = cls(robot, P, fault=fault, duration_s=0.2)
    healthy = cls(robot, P, duration_s=0.2)
    x1 = np.array([[0.1, -0.2, 0.3, 0.05, -0.1, 0.2]])
    x2 = np.array([[0.2, 0.1, -0.1, 0.3, -0.2, 0.1]])
    s_f, s_h = faulted.initial_state(x1, x2), healthy.initial_state(x1, x2)
    u = HOVER * np.array([[1.05, 0.97, 1.1, 0.92, 1.0, 1.01]])
    w_f = faulted.log_extra(s_f, 0, u)
    np.testing.assert_allclose(w_f["rotor_effectiveness"], rho)
    applied_thrust = faulted.period(s_f, 0, u).thrust
    u_virtual = virtual_input(u, faulted.rotations(s_f), robot.allocation)
    applied = virtual_input(applied_thrust, faulted.rotations(s_f), robot.allocation)
    np.testing.assert_allclose(applied, rho * u_virtual, rtol=1e-13, atol=1e-13)
    for k in range(100):
        s_f, s_h = faulted.step(s_f, k, u), healthy.step(s_h, k, rho * u)
    for a, b in zip(faulted.channels(s_f), healthy.channels(s_h), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-13)


def _fd_gamma(plant, state, k, u):
    """gamma by a forward difference of x2 over one (tiny) control period."""
    x1, x2 = plant.channels(state)
    x2_next = plant.channels(plant.step(state, k, u))[1]
    xdd = (x2_next - x2) / plant.dt_s
    u_virtual = virtual_input(u, plant.rotations(state), plant.robot.allocation)
    return xdd - plant.nominal.drift(x2) - plant.nominal.input_gain * u_virtual


@pytest.fixture(scope="module")
def borinot():
    """example-robot-data's borinot: its airframe CoM is off the base-link origin."""
    return load_borinot()


@pytest.mark.parametrize("which", ["default", "borinot"])
@pytest.mark.parametrize("name", ["rigid-lumped", "rigid-exact", "multibody"])
def test_true_gamma_is_xdd_minus_f_minus_g_u_by_finite_differences(robot, borinot, name, which):
    """Tumbling, tilted, moving arm, a per-rotor sinusoidal fault, the lumped term and noise;
    on the default robot and on one whose airframe CoM is off its base-link origin."""
    robot = borinot if which == "borinot" else robot
    assert (np.abs(robot.airframe_com_m).max() > 0.01) == (which == "borinot")
    dt = 1e-6
    t0 = 9.0
    motion = CycloidMotion((-0.3, 0.4), (0.5, -0.2), start_s=t0 - 0.5, duration_s=1.0)
    fault = FaultModel(PaperFaultSchedule() * StepEffectiveness(0.0, 0.9), acts_on="rotors")
    noise = BoundedUniformNoise(0.5, rate_hz=100.0, seeds=(4, 5), duration_s=t0 + 1e-3)
    kwargs = {"fault": fault, "noise": noise, "arm_motion": motion}
    kwargs |= {"dt_s": dt, "duration_s": t0 + 1e-4}
    if name == "rigid-lumped":
        plant = RigidLumpedPlant(robot, P, arm_term=LumpedArmTerm("paper"), **kwargs)
    else:
        plant = (RigidExactPlant if name == "rigid-exact" else MultibodyPlant)(robot, P, **kwargs)
    x1 = np.array([[0.1, 0.2, -0.3, 0.2, -0.3, 0.5], [0.0, 0.0, 1.0, -0.1, 0.1, -2.0]])
    x2 = np.array([[0.5, -0.4, 0.3, 1.2, -0.8, 0.6], [-0.2, 0.1, 0.0, -0.5, 0.9, 1.1]])
    state = plant.initial_state(x1, x2)
    if name == "multibody":  # put the arm on its reference (a servo transient is stiff)
        q_ref, v_ref, _ = motion(t0)
        state[0][:, robot.arm_q_idx] = q_ref
        state[1][:, robot.arm_v_idx] = v_ref
    k = int(round(t0 / dt))
    u = HOVER * np.array([[1.2, 0.8, 1.1, 0.9, 1.05, 0.95], [0.7, 1.3, 0.9, 1.1, 1.0, 1.0]])
    gamma = plant.true_gamma(state, k, u)
    np.testing.assert_allclose(_fd_gamma(plant, state, k, u), gamma, rtol=1e-5, atol=5e-5)
    assert np.abs(gamma).max() > 0.3  # the terms are there
    x1_back, x2_back = plant.channels(plant.initial_state(x1, x2))
    np.testing.assert_allclose(x1_back, x1, atol=1e-12)
    np.testing.assert_allclose(x2_back, x2, atol=1e-12)


@pytest.mark.parametrize(("reading", "divisor"), [("paper", 1.0), ("torque", 0.29)])
def test_lumped_d_tau_is_a_body_y_torque_and_noise_an_exact_channel_term(robot, reading, divisor):
    """At level hover on rigid-lumped (the nominal model's mass and inertia), gamma is exactly
    d_tau on pitch (paper reading; d_tau / Iyy in the torque reading) plus the noise."""
    noise = BoundedUniformNoise(0.018, seeds=3, duration_s=10.0)
    plant = RigidLumpedPlant(robot, P, noise=noise, arm_term=LumpedArmTerm(reading))
    state = plant.initial_state(np.zeros((1, 6)), np.zeros((1, 6)))
    k = 9000  # t = 9 s: d_tau = 0.18 cos(3 pi) = -0.18
    gamma = plant.true_gamma(state, k, HOVER)
    expected = noise.at_time(9.0).copy()
    expected[0, 4] += -0.18 / divisor
    np.testing.assert_allclose(gamma, expected, atol=1e-12)
    wrench = plant.log_extra(state, k, HOVER)["arm_wrench_body"]
    np.testing.assert_allclose(wrench, [[0, 0, 0, 0, -0.18 * 0.29 / divisor, 0]], atol=1e-15)


def test_arm_reaction_equals_the_coupling_reaction_wrench(robot, rng):
    reaction = ArmReaction(robot)
    for _ in range(10):
        q, v, a = random_state(robot, rng)
        np.testing.assert_allclose(reaction(q, v, a), reaction_wrench(robot, q, v, a), atol=1e-12)


def test_rigid_exact_uses_the_arm_wrench_at_zero_airframe_acceleration(robot, rng):
    motion = CycloidMotion(start_s=0.0, duration_s=1.0)
    plant = RigidExactPlant(robot, P, arm_motion=motion, duration_s=1.0)
    x1 = np.array([[0.0, 0.0, 0.0, 0.3, -0.2, 0.4]])
    x2 = rng.normal(size=(1, 6))
    state = plant.initial_state(x1, x2)
    k = 300
    logged = plant.log_extra(state, k, HOVER)
    q_arm, v_arm, a_arm = motion(k * plant.dt_s)
    q_body, v_body = state[0][0], state[1][0]
    q = robot.configuration(q_body[:3], q_body[3:7], q_arm)
    v = np.concatenate([v_body, v_arm])
    a = np.concatenate([np.zeros(6), a_arm])
    expected = reaction_wrench(robot, q, v, a)
    np.testing.assert_allclose(logged["arm_wrench_body"][0], expected, atol=1e-12)
    np.testing.assert_allclose(logged["q_arm_rad"][0], q_arm, atol=1e-15)
    assert np.abs(expected[3:]).max() > 0.1  # gravity and arm motion: a real torque
    # and the body's acceleration is Newton-Euler of the airframe under rotors + that wrench
    model = rigid_body_model(robot.airframe_mass_kg, robot.airframe_inertia_kg_m2, G)
    wrench = robot.allocation @ HOVER[0] + expected
    a_body = pin.aba(model, model.createData(), q_body, v_body, wrench)
    np.testing.assert_allclose(
        plant.period(state, k, HOVER).first_stage_accel[0], a_body, atol=1e-12
    )


@pytest.mark.parametrize("name", ["rigid-lumped", "rigid-exact", "multibody"])
def test_a_batch_equals_its_members_run_alone_bit_for_bit(robot, name):
    scenario = load_scenario("paper-exp1")
    seeds = [3, 11, 42]
    x1 = np.array(
        [[0.0, 0.2, 0.2, 0.0, -0.1, 0.0], [0.1, 0.0, 0.5, 0.1, 0.0, 0.3], [0, 0, 0, 0, 0, 0]]
    )
    x2 = np.array([[0.1, 0.0, 0.0, 0.2, -0.1, 0.05]]) * [[1.0], [2.0], [-1.0]]
    u = HOVER * np.array([[1.01], [0.99], [1.02]]) * [[1, 1.01, 0.99, 1, 1.02, 0.98]]
    batch = make_plant(name, scenario, seeds, P, robot)
    state = batch.initial_state(x1, x2)
    k0 = 7990  # across the 8 s fault step, noise changes, arm start
    logs = []
    for k in range(k0, k0 + 30):
        logs.append(batch.true_gamma(state, k, u))
        state = batch.step(state, k, u)
    for i, seed in enumerate(seeds):
        single = make_plant(name, scenario, [seed], P, robot)
        s1 = single.initial_state(x1[i : i + 1], x2[i : i + 1])
        for j, k in enumerate(range(k0, k0 + 30)):
            np.testing.assert_array_equal(
                single.true_gamma(s1, k, u[i : i + 1]), logs[j][i : i + 1]
            )
            s1 = single.step(s1, k, u[i : i + 1])
        np.testing.assert_array_equal(s1[0], state[0][i : i + 1])
        np.testing.assert_array_equal(s1[1], state[1][i : i + 1])


def test_factory_builds_each_plant_and_names_the_valid_ones(robot):
    scenario = load_scenario("paper-exp1")
    assert PLANT_NAMES == ("paper", "rigid-lumped", "rigid-exact", "multibody", "vehicle")
    types = [PaperPlant, RigidLumpedPlant, RigidExactPlant, MultibodyPlant, VehiclePlant]
    for name, cls in zip(PLANT_NAMES, types, strict=True):
        plant = make_plant(name, scenario, [0, 1], P, robot)
        assert type(plant) is cls and plant.name == name
        assert plant.dt_s == scenario.dt_s
    lumped = make_plant("rigid-lumped", scenario, [0], P, robot)
    assert lumped.arm_term == LumpedArmTerm("paper", 0.29)
    with pytest.raises(
        UnknownNameError,
        match=r"unknown plant 'rigid'; valid plants: paper, rigid-lumped, rigid-pitch-exact, "
        r"rigid-exact, multibody, vehicle",
    ):
        make_plant("rigid", scenario, [0], P, robot)
