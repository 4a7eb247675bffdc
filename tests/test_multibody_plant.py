"""The multibody plant (the truth): composite rigid body, exact hover, momentum, CF4's order,
agreement with the local-coordinate RK4, the rotor wrench, and the rigid-exact fidelity gap."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from aero_pin.coupling import reaction_wrench
from aero_pin.coupling.arm_motion import CycloidMotion
from aero_pin.coupling.study import free_floating_accel, without_gravity
from aero_pin.dynamics import lie_rk4_step
from aero_pin.dynamics.cf4 import CommutatorFreeRK4
from aero_pin.params import ArmParams, VehicleParams
from aero_pin.plants.factory import robot_for_params
from aero_pin.plants.multibody import MultibodyPlant, rotor_wrench_matrix
from aero_pin.plants.rigid import RigidExactPlant, rigid_body_model
from aero_pin.robot import allocation_matrix

ZEROS = np.zeros((1, 6))


def trim_thrust(robot, plant, state) -> np.ndarray:
    """Rotor thrusts (1, 6) whose wrench cancels gravity on the whole robot at rest."""
    model = robot.model
    gravity = pin.rnea(model, model.createData(), state[0][0], *[np.zeros(model.nv)] * 2)
    thrust, *_ = np.linalg.lstsq(rotor_wrench_matrix(robot), gravity[:6], rcond=None)
    return thrust[None]


def still_at(q_arm) -> CycloidMotion:
    q = tuple(float(x) for x in q_arm)
    return CycloidMotion(q, q, start_s=0.0, duration_s=1.0)


def test_rotor_wrench_matrix_is_the_allocation_about_the_base_origin(robot):
    expected = allocation_matrix(
        robot.rotor_positions_m,
        robot.rotor_axes,
        robot.spins,
        robot.sidecar.yaw_moment_coeff_m,
        about_point_m=np.zeros(3),
    )
    np.testing.assert_allclose(rotor_wrench_matrix(robot), expected, atol=1e-15)


def test_fixed_arm_equals_the_composite_rigid_body(robot):
    """Arm held at a bent pose, asymmetric thrust, tumbling start: the base follows a single
    rigid body with the composite mass, CoM and inertia of that pose, to 1e-9 over 1 s."""
    q_arm = np.radians([35.0, -50.0])
    plant = MultibodyPlant(robot, arm_motion=still_at(q_arm), duration_s=1.0)
    x1 = np.array([[0.1, -0.2, 0.3, 0.1, -0.2, 0.3]])
    x2 = np.array([[0.2, -0.1, 0.3, 0.5, -0.4, 0.8]])
    state = plant.initial_state(x1, x2)
    thrust = trim_thrust(robot, plant, state) * [[1.1, 0.95, 1.0, 1.05, 0.9, 1.0]]

    model, data = robot.model, robot.model.createData()
    pin.crba(model, data, state[0][0])
    composite = data.Ycrb[1]
    body = rigid_body_model(composite.mass, composite.inertia, 9.8, composite.lever)
    body_data = body.createData()
    wrench = rotor_wrench_matrix(robot) @ thrust[0]
    cf4 = CommutatorFreeRK4(body, plant.dt_s)
    q, v = state[0][0, :7].copy(), state[1][0, :6].copy()
    worst = 0.0
    for k in range(1000):
        state = plant.step(state, k, thrust)
        q, v = cf4.step(q, v, lambda j, q, v: pin.aba(body, body_data, q, v, wrench))
        gap = np.abs(pin.difference(body, q, state[0][0, :7])).max()
        worst = max(worst, gap, np.abs(v - state[1][0, :6]).max())
    assert worst < 1e-9
    np.testing.assert_allclose(state[0][0, 7:], q_arm, atol=1e-12)  # the servo held the arm
    assert np.abs(pin.log3(pin.Quaternion(q[[6, 3, 4, 5]]).toRotationMatrix())).max() > 0.3


def test_exact_trim_thrust_with_the_arm_still_hovers(robot):
    plant = MultibodyPlant(robot, duration_s=1.0)  # the cycloid starts at 8 s: arm at q0
    state = plant.initial_state(ZEROS, ZEROS)
    thrust = trim_thrust(robot, plant, state)
    assert np.ptp(thrust) > 0.5  # the arm's moment needs unequal thrusts
    x1_start = plant.channels(state)[0]
    drift = 0.0
    for k in range(1000):
        state = plant.step(state, k, thrust)
        x1, x2 = plant.channels(state)
        drift = max(drift, np.abs(x1 - x1_start).max(), np.abs(x2).max())
    assert drift < 1e-12


def test_momentum_is_conserved_with_g0_and_no_thrust_while_the_arm_moves(robot):
    free = without_gravity(robot)
    motion = CycloidMotion(start_s=0.05, duration_s=0.5)
    plant = MultibodyPlant(free, arm_motion=motion, duration_s=0.6)
    state = plant.initial_state(ZEROS, ZEROS)
    data = free.model.createData()
    worst, tracking = 0.0, 0.0
    for k in range(600):
        state = plant.step(state, k, ZEROS)
        q, v = state[0][0], state[1][0]
        worst = max(worst, np.abs(pin.computeCentroidalMomentum(free.model, data, q, v)).max())
        tracking = max(tracking, np.abs(q[7:] - motion((k + 1) * plant.dt_s)[0]).max())
    assert worst < 2e-9  # RK4 truncation (it falls 16x with half the step)
    assert tracking < 1e-9  # the servo follows the cycloid
    assert abs(plant.channels(state)[0][0, 4]) > 1e-3  # and the airframe pitched in reaction


def _free_tumbling_run(robot, n, t_end=0.4):
    """g = 0, the arm on a cycloid from t = 0 (smooth inside the window), a tumbling start."""
    free = without_gravity(robot)
    motion = CycloidMotion(start_s=0.0, duration_s=1.0)
    plant = MultibodyPlant(free, arm_motion=motion, dt_s=t_end / n, duration_s=t_end)
    x2 = np.array([[0.3, -0.2, 0.1, 2.0, -1.5, 3.0]])
    state = plant.initial_state(ZEROS, x2)
    thrust = np.array([[1.0, 2.0, 0.5, 1.5, 1.0, 0.2]])
    for k in range(n):
        state = plant.step(state, k, thrust)
    return free.model, state[0][0], state[1][0]


def test_multibody_plant_is_fourth_order(robot):
    model, q_ref, v_ref = _free_tumbling_run(robot, 3200)
    errors = []
    for n in (100, 200, 400):
        _, q, v = _free_tumbling_run(robot, n)
        errors.append(np.linalg.norm(pin.difference(model, q_ref, q)) + np.linalg.norm(v - v_ref))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(13 < r < 19 for r in ratios), (errors, ratios)


def test_cf4_agrees_with_the_local_coordinate_rk4(robot):
    """Same free-floating dynamics (the coupling study's), CF4 against lie_rk4_step."""
    free = without_gravity(robot)
    motion = CycloidMotion(start_s=0.0, duration_s=0.5)
    accel = free_floating_accel(free, lambda t: motion(t)[2])
    dt = 2e-3
    q0 = free.configuration(q_arm_rad=motion.q0_rad)
    v0 = np.zeros(free.model.nv)
    v0[:6] = [0.3, -0.2, 0.1, 2.0, -1.5, 3.0]
    cf4 = CommutatorFreeRK4(free.model, dt)
    stage_time = (0.0, 0.5 * dt, dt)
    q_a, v_a, q_b, v_b = q0, v0, q0, v0
    for k in range(200):
        q_a, v_a = lie_rk4_step(free.model, k * dt, q_a, v_a, dt, accel)
        q_b, v_b = cf4.step(q_b, v_b, lambda j, q, v, t=k * dt: accel(t + stage_time[j], q, v))
    gap = np.linalg.norm(pin.difference(free.model, q_a, q_b)) + np.linalg.norm(v_a - v_b)
    assert gap < 1e-8
    assert np.linalg.norm(v_a[:6] - v0[:6]) > 0.1  # the arm changed the airframe's motion


def test_logged_arm_wrench_is_the_reaction_at_the_true_state(robot):
    plant = MultibodyPlant(robot, arm_motion=CycloidMotion(start_s=0.0, duration_s=1.0))
    x2 = np.array([[0.1, 0.2, -0.1, 0.4, -0.3, 0.2]])
    state = plant.initial_state(np.array([[0, 0, 0, 0.2, -0.1, 0.5]]), x2)
    thrust = trim_thrust(robot, plant, state)
    for k in range(200):
        state = plant.step(state, k, thrust)
    logged = plant.log_extra(state, 200, thrust)
    q, v = state[0][0], state[1][0]
    a = plant.period(state, 200, thrust).first_stage_accel[0]
    np.testing.assert_allclose(
        logged["arm_wrench_body"][0], reaction_wrench(robot, q, v, a), atol=1e-12
    )
    np.testing.assert_array_equal(logged["q_arm_rad"][0], q[7:])
    np.testing.assert_array_equal(logged["base_quaternion_xyzw"][0], q[3:7])


def _airframe_com(plant, state) -> np.ndarray:
    """The airframe's own CoM in the world (N, 3): the multibody plant's position channels
    are the system CoM, the rigid plants' the airframe CoM."""
    if isinstance(plant, MultibodyPlant):
        return state[0][:, :3] + plant.rotations(state) @ plant.robot.airframe_com_m
    return plant.channels(state)[0][:, :3]


def _fidelity_gap(scale: float) -> float:
    """Max gap rigid-exact vs multibody (airframe CoM displacement and attitude), open loop at
    trim, fast arm swing, 0.6 s."""
    params = VehicleParams(arm=ArmParams().scaled(scale))
    robot = robot_for_params(params)
    motion = CycloidMotion(start_s=0.05, duration_s=0.5)
    truth = MultibodyPlant(robot, params, arm_motion=motion, duration_s=0.6)
    rigid = RigidExactPlant(robot, params, arm_motion=motion, duration_s=0.6)
    s_true, s_rigid = truth.initial_state(ZEROS, ZEROS), rigid.initial_state(ZEROS, ZEROS)
    thrust = trim_thrust(robot, truth, s_true)
    start_true, start_rigid = _airframe_com(truth, s_true), _airframe_com(rigid, s_rigid)
    gap = 0.0
    for k in range(600):
        s_true, s_rigid = truth.step(s_true, k, thrust), rigid.step(s_rigid, k, thrust)
        moved = (_airframe_com(truth, s_true) - start_true) - (
            _airframe_com(rigid, s_rigid) - start_rigid
        )
        turned = truth.channels(s_true)[0][:, 3:] - rigid.channels(s_rigid)[0][:, 3:]
        gap = max(gap, np.abs(moved).max(), np.abs(turned).max())
    return gap


def test_rigid_exact_matches_multibody_for_a_light_arm_and_drifts_with_arm_mass():
    light, heavy = _fidelity_gap(0.01), _fidelity_gap(1.0)
    print(f"rigid-exact vs multibody channel gap: arm x0.01 {light:.3g}, arm x1 {heavy:.3g}")
    message = f"gap at arm mass x0.01 = {light:.3g}, at x1 = {heavy:.3g}"
    assert light < 1e-5, message
    assert heavy > 1e3 * light, message


@pytest.mark.parametrize("which", ["default", "borinot"])
def test_position_channels_are_the_system_com_which_obeys_the_total_mass_equation(which):
    """The multibody plant measures the whole system's CoM: pin.centerOfMass of the state, and
    with no fault or noise its true gamma on x, y, z is zero whatever the arm does
    (m_T a_com = R T z + m_T g is exact)."""
    from aero_pin import load_borinot

    robot = load_borinot() if which == "borinot" else robot_for_params(VehicleParams())
    motion = CycloidMotion((-0.3, 0.4), (0.5, -0.2), start_s=0.0, duration_s=0.5)
    plant = MultibodyPlant(robot, robot.nominal_vehicle(), arm_motion=motion, duration_s=0.3)
    x1 = np.array([[0.1, -0.2, 0.3, 0.2, -0.3, 0.5]])
    x2 = np.array([[0.5, -0.4, 0.3, 1.2, -0.8, 0.6]])
    state = plant.initial_state(x1, x2)
    np.testing.assert_allclose(plant.channels(state)[0], x1, atol=1e-12)
    np.testing.assert_allclose(plant.channels(state)[1], x2, atol=1e-12)
    thrust = np.array([[6.0, 7.5, 5.5, 8.0, 6.5, 7.0]])
    for k in range(150):
        state = plant.step(state, k, thrust)
    data = robot.model.createData()
    com = pin.centerOfMass(robot.model, data, state[0][0], state[1][0])
    np.testing.assert_allclose(plant.channels(state)[0][0, :3], com, atol=1e-15)
    gamma = plant.true_gamma(state, 150, thrust)
    assert np.abs(gamma[0, :3]).max() < 1e-10, gamma
    assert np.abs(gamma[0, 3:]).max() > 1e-3  # the attitude channels do see the arm
