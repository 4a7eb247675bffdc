"""The vehicle plant's air: the 1 - cos gust against its formula, the drag's deceleration
against the closed form of dv/dt = -(c/m) v |v|, the hover's tilt in a steady wind against
the force balance, still air without drag as the multibody plant, and the refusals."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest
from scipy.optimize import brentq

from aero_pin.disturbances import NoFault
from aero_pin.exceptions import ConfigError, ScenarioError
from aero_pin.plants.factory import make_plant
from aero_pin.scenarios import load_scenario
from aero_pin.scenarios.document import scenario_toml
from aero_pin.scenarios.loader import parse_scenario
from aero_pin.sim.loop import LOGGED
from aero_pin.sim.runner import run_scenario
from aero_pin.vehicle.air import Aero, Wind


def test_the_gust_is_one_minus_cosine_over_its_length():
    wind = Wind(mean_m_s=(1.0, 0.0, 0.0), gust_amplitude_m_s=4.0, gust_direction=(0, 3, 4),
                gust_start_s=2.0, gust_length_s=0.5)  # fmt: skip
    t = np.array([0.0, 2.0, 2.125, 2.25, 2.5, 3.0])
    # 1/4 of the way: A/2 (1 - cos(pi/2)) = 2; half way: the peak A = 4; the end: 0
    speed = np.array([0.0, 0.0, 2.0, 4.0, 0.0, 0.0])
    expected = np.tile([1.0, 0.0, 0.0], (6, 1))
    expected[:, 1:] += speed[:, None] * np.array([0.6, 0.8])
    np.testing.assert_allclose(wind.velocity(t), expected, atol=1e-12)


@pytest.fixture(scope="module")
def hover():
    scenario = load_scenario("paper-exp1")
    return dataclasses.replace(
        scenario, x0=scenario.xd, fault_schedule=NoFault(), arm_term=None,
        noise_bound=(0.0,) * 6, arm_motion=dataclasses.replace(scenario.arm_motion, start_s=100.0),
    )  # fmt: skip


def _hover_thrust(robot, plant, state):
    """Thrusts whose wrench on the base cancels gravity at the state (least squares)."""
    import pinocchio as pin

    from aero_pin.plants.multibody import rotor_wrench_matrix

    q = state[0][0]
    gravity = pin.rnea(robot.model, robot.model.createData(), q, np.zeros(robot.model.nv),
                       np.zeros(robot.model.nv))  # fmt: skip
    thrust, *_ = np.linalg.lstsq(rotor_wrench_matrix(robot), gravity[:6], rcond=None)
    return thrust[None]


def test_drag_slows_a_level_vehicle_as_the_closed_form(robot, hover):
    # hovering thrusts, 4 m/s along x, drag on x only: dv/dt = -(c/m) v |v| for the point the
    # drag acts at (the system CoM at the arm's start), so v(t) = v0 / (1 + c v0 t / m)
    c, v0 = 0.2, 4.0
    scenario = dataclasses.replace(hover, duration_s=1.0, aero=Aero((c, 0.0, 0.0)))
    plant = make_plant("vehicle", scenario, [0], robot=robot)
    state = plant.initial_state(np.array([scenario.x0]), np.array([[v0, 0, 0, 0, 0, 0]]))
    thrust = _hover_thrust(robot, plant, state)
    m = robot.total_mass_kg
    for k in range(500):
        state = plant.step(state, k, thrust)
    vx = plant.channels(state)[1][0, 0]
    assert vx == pytest.approx(v0 / (1.0 + c * v0 * 0.5 / m), rel=2e-6)


def test_a_steady_wind_tilts_the_hover_as_the_force_balance_says(robot, hover):
    c, w = 0.3, 5.0
    scenario = dataclasses.replace(
        hover, duration_s=6.0, wind=Wind(mean_m_s=(w, 0.0, 0.0)), aero=Aero((c, c, c))
    )
    result = run_scenario(scenario, plant="vehicle", robot=robot).result
    m_g = robot.total_mass_kg * robot.gravity_m_s2
    # body x: the drag c (w cos theta)^2 balances the weight's component -m g sin theta
    theta = brentq(lambda th: m_g * math.sin(th) + c * (w * math.cos(th)) ** 2, -1.0, 0.0)
    assert result.x[-1, 0, 4] == pytest.approx(theta, abs=2e-4)
    assert abs(math.degrees(theta)) > 5.0  # a real tilt
    np.testing.assert_allclose(result.x[-1, 0, :3], scenario.xd[:3], atol=1e-5)  # held


def test_wind_without_drag_is_the_multibody_plant(robot):
    scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=0.5)
    a = run_scenario(scenario, plant="multibody", robot=robot).result
    windy = dataclasses.replace(scenario, wind=Wind(mean_m_s=(3.0, 1.0, 0.0)))
    b = run_scenario(windy, plant="vehicle", robot=robot).result
    for name in LOGGED:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_bad_air_is_refused_and_good_air_round_trips():
    base = scenario_toml(dataclasses.replace(load_scenario("paper-exp1"), duration_s=2.0))
    for table, message in (
        ("[wind]\nmean_m_s = [1.0, 2.0]", "mean_m_s = \\[1.0, 2.0\\] is not allowed"),
        ("[wind]\ngust_amplitude_m_s = 2.0\ngust_start_s = 5.0", "not inside the run"),
        ("[wind]\ngust_direction = [0.0, 0.0, 0.0]", "has no direction"),
        ("[wind]\ngust_length_s = 0.0", "gust_length_s = 0.0 is not allowed"),
        ("[aero]\nbody_drag_coeff_n_s2_m2 = [0.1, -0.1, 0.0]", "each must be >= 0"),
        ("[aero]\ndrag = 0.1", "unknown key"),
    ):
        with pytest.raises(ScenarioError, match=message):
            parse_scenario(tomllib.loads(base + "\n" + table + "\n"), "bad.toml")
    text = (
        base
        + "\n[wind]\nmean_m_s = [2.0, 0.0, 0.0]\ngust_amplitude_m_s = 3.0\n"
        + ("gust_start_s = 1.0\n[aero]\nbody_drag_coeff_n_s2_m2 = [0.2, 0.2, 0.4]\n")
    )
    ok = parse_scenario(tomllib.loads(text), "ok.toml")
    assert ok.wind.gust_amplitude_m_s == 3.0 and ok.aero.body_drag_coeff_n_s2_m2[2] == 0.4
    assert parse_scenario(tomllib.loads(scenario_toml(ok)), "again.toml") == ok
    with pytest.raises(ConfigError, match="is not a Wind"):
        dataclasses.replace(ok, wind={"mean_m_s": [1, 0, 0]})


def _with_radius(robot, radius_m):
    """``robot`` with every rotor's sidecar ``radius_m`` set."""
    rotors = tuple(dataclasses.replace(r, radius_m=radius_m) for r in robot.sidecar.rotors)
    return dataclasses.replace(robot, sidecar=dataclasses.replace(robot.sidecar, rotors=rotors))


def _first_accels(robot, scenarios, x1, x2, thrust_scale=1.0):
    """The first stage's accelerations (nv,) of the vehicle plant under each scenario from
    one state, under the hover thrusts of the first times ``thrust_scale``; and that state
    and the thrusts."""
    plants = [make_plant("vehicle", s, [0], robot=robot) for s in scenarios]
    states = [p.initial_state(x1, x2) for p in plants]
    thrust = _hover_thrust(robot, plants[0], states[0]) * thrust_scale
    accels = [
        p.period(s, 0, thrust).first_stage_accel[0] for p, s in zip(plants, states, strict=True)
    ]
    return accels, states[0], thrust, plants


@pytest.mark.parametrize("lagged", [False, True])
def test_the_rotor_drag_of_one_stage_is_the_hand_computation(robot, hover, lagged):
    import pinocchio as pin

    from aero_pin.vehicle.rotor_dynamics import RotorDynamics

    # a tilted, turning, moving vehicle in a wind: F_i = -|w_i| c v_perp at each rotor centre
    c, wind = 50 * 8.06428e-05, Wind(mean_m_s=(1.0, 2.0, -0.5))
    base = dataclasses.replace(hover, duration_s=0.1, wind=wind)
    if lagged:
        base = dataclasses.replace(base, rotor_dynamics=RotorDynamics(0.02, 0.03))
    drag = dataclasses.replace(base, aero=Aero(rotor_drag_coeff_n_s2_m=c))
    x1 = np.array([[0.1, -0.2, 1.0, 0.05, -0.08, 0.3]])
    x2 = np.array([[3.0, -1.0, 0.5, 0.2, -0.1, 0.3]])
    scale = np.linspace(0.8, 1.2, robot.n_rotors)
    (a0, a1), state, thrust, _ = _first_accels(robot, [base, drag], x1, x2, scale)
    model, q, v = robot.model, state[0][0], state[1][0]
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    # the rotor's speed: the lagged one (the state's, at the period's start), else from T
    k_f = robot.thrust_limits_n[1] / 838.0**2
    speeds = state[2][0] if lagged else np.sqrt(thrust[0] / k_f)
    tau = np.zeros(model.nv)
    for i, frame in enumerate(robot.rotor_frame_ids):
        rel = pin.getFrameVelocity(model, data, frame, pin.LOCAL_WORLD_ALIGNED).linear
        rel = rel - np.asarray(wind.mean_m_s)
        axis = data.oMf[frame].rotation[:, 2]
        force = -speeds[i] * c * (rel - rel.dot(axis) * axis)
        jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        tau += jacobian[:3].T @ force
    assert np.linalg.norm(tau[:3]) > 1.0  # a real force [N]
    # the servo holds the arm's acceleration, so the base answers with its locked inertia
    inertia = pin.crba(model, data, q)[:6, :6]
    np.testing.assert_allclose(a1[:6] - a0[:6], np.linalg.solve(inertia, tau[:6]), rtol=1e-9)
    np.testing.assert_allclose(a1[6:], a0[6:], rtol=0, atol=1e-9)


def test_a_steady_wind_tilts_the_hover_against_the_rotor_drag(robot, hover):
    c, w = 4e-4, 5.0
    scenario = dataclasses.replace(
        hover, duration_s=6.0, wind=Wind(mean_m_s=(w, 0.0, 0.0)),
        aero=Aero(rotor_drag_coeff_n_s2_m=c),
    )  # fmt: skip
    result = run_scenario(scenario, plant="vehicle", robot=robot).result
    # off the tilted axes the wind is w cos(theta): m g sin(theta) = c w cos(theta) sum |w_i|
    speeds = np.sqrt(result.extra["rotor_thrust_n"][-1, 0] / (15.0 / 838.0**2))
    m_g = robot.total_mass_kg * robot.gravity_m_s2
    theta = -math.atan(c * w * speeds.sum() / m_g)
    assert result.x[-1, 0, 4] == pytest.approx(theta, abs=2e-4)
    assert abs(math.degrees(theta)) > 5.0  # a real tilt
    np.testing.assert_allclose(result.x[-1, 0, :3], scenario.xd[:3], atol=1e-5)  # held


@pytest.mark.parametrize("height_over_radius", [0.5, 1.0, 2.0, 0.3, 0.25, 0.1])
def test_the_ground_lifts_a_hover_by_the_cheeseman_bennett_ratio(robot, hover, height_over_radius):
    radius = 0.4  # z / R = 0.1 keeps the channel point (under the rotors) above the plane
    robot = _with_radius(robot, radius)
    x1, x2 = np.array([hover.x0]), np.zeros((1, 6))
    start = make_plant("vehicle", hover, [0], robot=robot).initial_state(x1, x2)[0][0]
    assert not np.any(robot.rotor_positions_m[:, 2]) and not np.any(start[3:6])  # level, flat
    ground = start[2] - height_over_radius * radius  # the rotors' height over it: z / R
    near = dataclasses.replace(hover, aero=Aero(ground_height_m=float(ground)))
    (a0, a1), state, thrust, plants = _first_accels(robot, [hover, near], x1, x2)
    # the hover thrust cancels gravity, so the extra (g - 1) T lifts the vehicle at (g - 1) g
    gain = 1.0 + (a1[2] - a0[2]) / robot.gravity_m_s2
    held = max(height_over_radius, 0.5)  # below z / R = 0.5 the gain stays 4/3 (no pole)
    assert gain == pytest.approx(1.0 / (1.0 - (1.0 / (4.0 * held)) ** 2), rel=1e-9)
    np.testing.assert_allclose(a1[[0, 1, 3, 4, 5]], a0[[0, 1, 3, 4, 5]], atol=1e-9)
    logged = plants[1].log_extra(state, 0, thrust)["rotor_thrust_n"]
    np.testing.assert_allclose(logged, thrust * gain, rtol=1e-9)  # what the rotors make


def test_every_air_force_off_is_the_multibody_plant(robot):
    scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=0.5)
    a = run_scenario(scenario, plant="multibody", robot=robot).result
    calm = dataclasses.replace(scenario, wind=Wind(turbulence_seed=4), aero=Aero())
    b = run_scenario(calm, plant="vehicle", robot=robot).result
    for name in LOGGED:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_bad_rotor_air_is_refused(robot, hover, tmp_path):
    from aero_pin.exceptions import RobotModelError
    from aero_pin.robot.sidecar import format_sidecar, parse_sidecar

    base = scenario_toml(dataclasses.replace(load_scenario("paper-exp1"), duration_s=2.0))
    z0 = load_scenario("paper-exp1").x0[2]
    for table, message in (
        ("rotor_drag_coeff_n_s2_m = -1e-4", "rotor_drag_coeff_n_s2_m = -0.0001 is not allowed"),
        (f"ground_height_m = {z0 + 0.5}", "is not below the vehicle's start"),
        ('ground_height_m = "low"', "ground_height_m = 'low' is not allowed"),
    ):
        with pytest.raises(ScenarioError, match=message):
            parse_scenario(tomllib.loads(base + "\n[aero]\n" + table + "\n"), "bad.toml")
    near = dataclasses.replace(hover, aero=Aero(ground_height_m=hover.x0[2] - 0.5))
    with pytest.raises(ConfigError, match="needs each rotor's radius_m in the rotor sidecar"):
        make_plant("vehicle", near, [0], robot=robot)
    under = dataclasses.replace(hover, aero=Aero(ground_height_m=hover.x0[2] - 0.01))
    plant = make_plant("vehicle", under, [0], robot=_with_radius(robot, 0.1))
    plant.initial_state(np.array([hover.x0]), np.zeros((1, 6)))  # level: the rotors are above
    tilted = np.array([hover.x0]) + [0.0, 0.0, 0.0, 0.0, 0.5, 0.0]  # pitched: one dips under
    with pytest.raises(ConfigError, match=r"rotor \d's centre starts .* under the ground plane"):
        plant.initial_state(tilted, np.zeros((1, 6)))
    text = format_sidecar(_with_radius(robot, 0.127).sidecar)
    assert parse_sidecar(text, "r.toml").rotors[2].radius_m == 0.127  # written and read
    for bad in ("-0.1", "0.0", "inf", '"big"'):
        with pytest.raises(RobotModelError, match="radius_m"):
            parse_sidecar(text.replace("radius_m = 0.127", f"radius_m = {bad}", 1), "r.toml")
