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
