"""The cascade control law: inversion, reference filter, allocation, the observer's inputs."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from aero_pin import load_robot
from aero_pin.control import make_controller
from aero_pin.control.cascade import CascadeLaw, CascadeSettings
from aero_pin.exceptions import ConfigError
from aero_pin.robot.virtual_input import virtual_input
from aero_pin.timing import Timing


def euler_to_rotation(angles):
    """Reference rotations R = Rz(psi) Ry(theta) Rx(phi) from Pinocchio, (N, 3, 3)."""
    return np.array([pin.rpy.rpyToMatrix(a) for a in angles])


@pytest.fixture(scope="module")
def law():
    robot = load_robot()
    return CascadeLaw(
        make_controller("nftsmc"), robot.allocation, robot.thrust_limits_n, Timing(1.0, 1e-3)
    )


def test_thrust_axis_is_the_third_column_of_the_rotation(rng):
    from aero_pin.control.cascade import thrust_axis

    angles = rng.uniform(-1.5, 1.5, (10, 3))
    np.testing.assert_allclose(thrust_axis(angles), euler_to_rotation(angles)[:, :, 2], atol=1e-15)


def test_inversion_recovers_the_attitude_that_points_the_thrust(law, rng):
    """Build U = U_z R(phi, theta, psi) e3, invert it, get phi and theta back."""
    angles = np.column_stack(
        [rng.uniform(-0.4, 0.4, 20), rng.uniform(-0.4, 0.4, 20), rng.uniform(-np.pi, np.pi, 20)]
    )
    thrust = rng.uniform(20, 60, 20)
    u = thrust[:, None] * euler_to_rotation(angles)[:, :, 2]
    u_z, phi, theta = law.attitude_command(u, angles[:, 2])
    np.testing.assert_allclose(u_z, thrust, rtol=1e-12)
    np.testing.assert_allclose(phi, angles[:, 0], atol=1e-12)
    np.testing.assert_allclose(theta, angles[:, 1], atol=1e-12)


def test_commanded_tilt_is_limited(law):
    u = np.array([[1e3, 0.0, 1.0]])  # almost horizontal thrust
    _, phi, theta = law.attitude_command(u, np.zeros(1))
    assert theta[0] == pytest.approx(CascadeSettings().max_tilt_rad)
    assert phi[0] == pytest.approx(0.0, abs=1e-12)


def test_reference_filter_is_the_exact_critically_damped_response(law):
    """A held step command: the filter's samples equal the ODE's solution at those times."""
    x1 = np.zeros((1, 6))
    state = law.start(x1, x1, x1)
    w = law.filter_rad_s
    ref = [state.ref[0, 1]]
    command = np.zeros((1, 2))
    command[0, 1] = 0.2
    for _ in range(200):
        r, rd = law.filter_step(state.ref, state.ref_rate, command)
        state = type(state)(state.controller, r, rd, state.ref_accel)
        ref.append(r[0, 1])
    sol = solve_ivp(
        lambda t, y: [y[1], w**2 * (0.2 - y[0]) - 2 * w * y[1]],
        (0, 0.2),
        [0, 0],
        t_eval=np.arange(201) * 1e-3,
        rtol=1e-12,
        atol=1e-14,
    )
    np.testing.assert_allclose(ref, sol.y[0], atol=1e-10)


def test_allocation_reproduces_the_wrench_when_not_saturated(law):
    robot = load_robot()
    wrench = np.array([[4.17 * 9.8, 0.3, -0.2, 0.05]])  # U_z, tau_x, tau_y, tau_z
    thrusts = wrench @ law._pinv.T
    assert np.all((thrusts > 0) & (thrusts < 15))
    np.testing.assert_allclose(robot.allocation[[2, 3, 4, 5]] @ thrusts[0], wrench[0], atol=1e-12)


def test_one_sample_gives_thrusts_within_limits_and_consistent_virtual_inputs(law, rng):
    """Far from the target the thrusts saturate but stay within limits, and the observer is
    told the virtual inputs those (clipped) thrusts produce at the measured attitude."""
    x1 = np.array([[5.0, -4.0, 3.0, 0.1, -0.1, 0.2]])
    x2 = np.zeros((1, 6))
    target = np.zeros((1, 6))
    state = law.start(x1, x2, target)
    f = np.zeros((1, 6))
    f[0, 2] = -9.8
    g = np.array([1 / 4.17] * 3 + [1 / 0.29, 1 / 0.29, 1 / 0.15])
    _, thrusts, u, _ = law(state, x1, x2, target, f, g, np.zeros((1, 6)))
    assert np.all(thrusts >= 0.0) and np.all(thrusts <= 15.0)
    assert np.any(thrusts == 15.0) or np.any(thrusts == 0.0)
    R = euler_to_rotation(x1[:, 3:6])
    np.testing.assert_allclose(u, virtual_input(thrusts, R, law.allocation), atol=1e-12)
    assert u[0, 2] == pytest.approx(thrusts.sum() * math.cos(0.1) * math.cos(-0.1), rel=1e-12)


def test_settings_are_validated():
    with pytest.raises(ConfigError, match="filter_rad_s = -1"):
        CascadeSettings(filter_rad_s=-1)
    with pytest.raises(ConfigError, match="max_tilt_rad = 2.0"):
        CascadeSettings(max_tilt_rad=2.0)


def test_the_designed_filter_follows_the_rule_from_the_gains():
    """Twice the position reaching law's rate at 1 mm, max over x, y, z (Table 2: z)."""
    from aero_pin.control import NFTSMCGains
    from aero_pin.control.cascade import designed_filter_rad_s

    g = NFTSMCGains.paper_table2()
    by_hand = max(g.k[i] * 1e-3 ** (g.alpha[i] - 1) / (g.eta[i] + g.zeta[i]) for i in range(3))
    assert designed_filter_rad_s(g) == pytest.approx(2 * by_hand, rel=1e-12)
    assert by_hand == pytest.approx(3.2 * 1e-3**-0.35 / 0.8, rel=1e-12)  # z: alpha 0.65
    slower = NFTSMCGains.from_channels({"z": {"k": 1.6}, "x": {"k": 1.6}, "y": {"k": 1.6}})
    assert designed_filter_rad_s(slower) == pytest.approx(designed_filter_rad_s(g) / 2)
    with pytest.raises(ConfigError, match="too fast for the control period"):
        CascadeLaw(
            make_controller("nftsmc"), np.eye(6), (np.zeros(6), np.ones(6)), Timing(1.0, 1e-2)
        )


@pytest.mark.parametrize("plant", ["rigid-lumped", "rigid-exact", "multibody"])
def test_a_noise_free_hover_with_the_arm_moving_has_no_limit_cycle(plant):
    """NFTSMC + FTO, no fault, no noise, hovering at the origin while the arm swings once:
    after the initial transient pitch stays within 2 mrad peak to peak, before and after the
    arm moves (the inherited 12 rad/s filter left 48-90 mrad)."""
    import dataclasses

    from aero_pin.coupling.arm_motion import CycloidMotion
    from aero_pin.disturbances import NoFault
    from aero_pin.scenarios import load_scenario
    from aero_pin.sim import run, run_spec

    scenario = dataclasses.replace(
        load_scenario("paper-exp1"),
        duration_s=9.0,
        fault_schedule=NoFault(),
        noise_bound=0.0,
        arm_term=None,
        x0=(0.0,) * 6,
        xd=(0.0,) * 6,
        arm_motion=dataclasses.replace(CycloidMotion(), start_s=4.0, duration_s=2.0),
    )
    result = run(run_spec(scenario, plant)).result
    t, pitch = result.t_s, result.x[:, 0, 4]
    for start, end in ((2.0, 4.0), (6.5, 9.0)):
        window = (t >= start) & (t <= end)
        assert np.ptp(pitch[window]) < 2e-3, (plant, start, np.ptp(pitch[window]))


def test_a_large_tilt_command_is_followed_within_the_rotors_authority(robot):
    """With the vehicle's nominal model given, the filter's acceleration for a 30 deg step
    starts at the hover torque authority over the inertia, and the reference closes in
    without overshoot; a small step sees the full designed bandwidth."""
    from aero_pin.control.cascade import tilt_accel_limit_rad_s2
    from aero_pin.plants.base import ChannelModel

    nominal = ChannelModel.from_params(robot.nominal_vehicle())
    law = CascadeLaw(
        make_controller("nftsmc"),
        robot.allocation,
        robot.thrust_limits_n,
        Timing(1.0, 1e-3),
        input_gain=nominal.input_gain,
        gravity_m_s2=nominal.gravity_m_s2,
    )
    limit = tilt_accel_limit_rad_s2(
        robot.allocation, robot.thrust_limits_n, nominal.input_gain, nominal.gravity_m_s2
    )
    # by hand: least-norm hover thrusts, the torque each rotor can add before a limit
    pinv = np.linalg.pinv(robot.allocation[[2, 3, 4, 5]])
    hover = pinv[:, 0] * robot.total_mass_kg * robot.gravity_m_s2
    room = np.minimum(robot.thrust_limits_n[1] - hover, hover - robot.thrust_limits_n[0])
    tau_pitch = np.min(room / np.abs(pinv[:, 2]))
    assert limit[1] == pytest.approx(tau_pitch / robot.nominal_vehicle().inertia_kg_m2[1])
    ref, rate = np.zeros((1, 2)), np.zeros((1, 2))
    command = np.array([[0.0, math.radians(30.0)]])
    assert law.reference_accel(ref, rate, command)[0, 1] == pytest.approx(limit[1])
    trace = []
    for _ in range(3000):
        ref, rate = law.filter_step(ref, rate, command)
        trace.append(ref[0, 1])
    trace = np.array(trace)
    assert np.all(np.diff(trace) >= -1e-15) and trace.max() <= command[0, 1] + 1e-12
    assert trace[-1] == pytest.approx(command[0, 1], abs=1e-4)
    small = np.array([[0.0, 1e-4]])
    assert law.filter_omega(np.zeros((1, 2)), small)[0, 1] == law.filter_rad_s
