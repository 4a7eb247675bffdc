"""The ``vehicle`` plant: rotor dynamics against their closed form, the plant with every
effect off against the multibody plant, and the scenario's ``[rotor_dynamics]`` table."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from aero_pin.control import NFTSMC
from aero_pin.disturbances import NoFault
from aero_pin.exceptions import ScenarioError
from aero_pin.kernels.rotor_lag import lagged_speed, rotor_stages_batch
from aero_pin.observers import FiniteTimeObserver
from aero_pin.plants.factory import make_plant
from aero_pin.scenarios import load_scenario
from aero_pin.scenarios.document import scenario_toml
from aero_pin.scenarios.loader import parse_scenario
from aero_pin.sim.loop import LOGGED, LoopTiming, run_closed_loop
from aero_pin.sim.runner import make_law, run_scenario
from aero_pin.vehicle.rotor_dynamics import RotorDynamics

UP, DOWN = 0.0125, 0.025  # s


def test_the_speed_reaches_63_percent_of_a_step_at_tau_up_and_down():
    for w0, w_cmd, tau in ((300.0, 500.0, UP), (500.0, 300.0, DOWN)):
        w = lagged_speed(w0, w_cmd, tau, 0.0, tau)
        assert (w - w0) / (w_cmd - w0) == pytest.approx(1.0 - math.exp(-1.0), abs=1e-14)
        assert lagged_speed(w0, w_cmd, tau, 0.0, 0.0) == w0


def test_a_slew_limit_ramps_then_joins_the_exponential_smoothly():
    w0, w_cmd, tau, slew = 100.0, 700.0, 0.02, 5000.0  # the gap 600 > slew tau = 100
    ramp_s = (600.0 - slew * tau) / slew
    assert lagged_speed(w0, w_cmd, tau, slew, 0.5 * ramp_s) == pytest.approx(
        w0 + slew * 0.5 * ramp_s, abs=1e-12
    )
    eps = 1e-7
    before = lagged_speed(w0, w_cmd, tau, slew, ramp_s - eps)
    after = lagged_speed(w0, w_cmd, tau, slew, ramp_s + eps)
    assert (after - before) / (2 * eps) == pytest.approx(slew, rel=1e-5)  # rate continuous
    late = lagged_speed(w0, w_cmd, tau, slew, ramp_s + tau)
    assert (w_cmd - late) == pytest.approx(slew * tau * math.exp(-1.0), rel=1e-12)
    # a gap the slew limit does not bind is the plain exponential
    assert lagged_speed(650.0, 700.0, tau, slew, tau) == lagged_speed(650.0, 700.0, tau, 0.0, tau)


def test_the_stage_thrusts_are_k_f_w_squared_along_the_lag_and_the_limits_hold():
    k_f = np.array([2e-5, 2e-5])
    command = np.array([[8.0, 50.0]])  # rotor 2 asks for more than the top speed gives
    speed = np.array([[400.0, 400.0]])
    stages = np.empty((1, 3, 2))
    h = 1e-3
    rotor_stages_batch(
        command, speed, k_f, np.zeros(2), np.full(2, 1000.0), UP, DOWN, 0.0, h, stages
    )
    w_cmd = math.sqrt(8.0 / 2e-5)  # 632.5 rad/s
    for s, t in enumerate((0.0, 0.5 * h, h)):
        w = w_cmd - (w_cmd - 400.0) * math.exp(-t / UP)
        assert stages[0, s, 0] == pytest.approx(2e-5 * w * w, rel=1e-14)
        w_top = 1000.0 - 600.0 * math.exp(-t / UP)
        assert stages[0, s, 1] == pytest.approx(2e-5 * w_top * w_top, rel=1e-14)
    assert speed[0, 0] == pytest.approx(w_cmd - (w_cmd - 400.0) * math.exp(-h / UP), rel=1e-14)


@pytest.fixture(scope="module")
def hover():
    """paper-exp1 with its arm held still and no faults, 1.5 s."""
    scenario = load_scenario("paper-exp1")
    motion = dataclasses.replace(scenario.arm_motion, start_s=100.0)
    return dataclasses.replace(
        scenario,
        duration_s=1.5,
        fault_schedule=NoFault(),
        arm_term=None,
        arm_motion=motion,
    )


def test_a_step_in_the_command_follows_the_closed_form_period_after_period(robot, hover):
    # the held command and the exact integration: n periods of the plant are the continuous
    # lag at t = n dt, and at t = tau the speed has covered 63.2 % of the step
    lag = RotorDynamics(0.02, DOWN)  # 20 periods of 1 ms
    plant = make_plant("vehicle", dataclasses.replace(hover, rotor_dynamics=lag), [0], robot=robot)
    state = plant.initial_state(*hover.initial_state(1))
    w0 = state[2][0].copy()
    k_f = lag.thrust_coeffs(robot.thrust_limits_n[1])
    target = (k_f * (1.3 * w0) ** 2)[None]  # 30 % faster on every rotor
    steps = round(lag.time_constant_up_s / plant.dt_s)
    for k in range(steps):
        state = plant.step(state, k, target)
    w = state[2][0]
    np.testing.assert_allclose((w - w0) / (0.3 * w0), 1.0 - math.exp(-1.0), rtol=1e-12)
    logged = plant.period(state, steps, target)
    np.testing.assert_allclose(logged.signals["rotor_thrust_n"][0], k_f * w * w, rtol=1e-13)
    np.testing.assert_array_equal(logged.signals["rotor_thrust_cmd_n"], target)


def test_with_every_effect_off_the_vehicle_is_the_multibody_plant_bit_for_bit(robot):
    scenario = dataclasses.replace(load_scenario("paper-exp2"), duration_s=0.6)
    a = run_scenario(scenario, plant="multibody", seeds=[1, 2], robot=robot).result
    b = run_scenario(scenario, plant="vehicle", seeds=[1, 2], robot=robot).result
    for name in LOGGED:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert list(a.extra) == list(b.extra)
    for name in a.extra:
        assert np.array_equal(a.extra[name], b.extra[name]), name


def test_the_lag_leaves_the_steady_thrust_unchanged(robot, hover):
    # unit DC gain: a held command is what the rotor makes once the transient has died out
    lag = RotorDynamics(UP, DOWN)
    plant = make_plant("vehicle", dataclasses.replace(hover, rotor_dynamics=lag), [0], robot=robot)
    state = plant.initial_state(*hover.initial_state(1))
    command = np.array([[4.0, 9.0, 6.0, 11.0, 2.0, 7.5]])  # faster and slower than hover
    steps = round(20 * DOWN / plant.dt_s)  # 20 time constants: e^-20 = 2e-9 of the step
    for k in range(steps):
        state = plant.step(state, k, command)
    actual = plant.period(state, steps, command).signals["rotor_thrust_n"]
    np.testing.assert_allclose(actual, command, rtol=1e-7)


def test_in_closed_loop_the_lagged_rotors_carry_the_weight_on_average(robot, hover):
    # the lag changes the loop's dynamics, not its trim: the mean total thrust of a hover is
    # the weight with the rotors lagging (12.5 / 25 ms) as with ideal rotors
    still = dataclasses.replace(hover, x0=hover.xd, duration_s=3.0)
    weight = robot.total_mass_kg * robot.gravity_m_s2
    for lag in (None, RotorDynamics(UP, DOWN)):
        result = run_scenario(
            dataclasses.replace(still, rotor_dynamics=lag), plant="vehicle", robot=robot
        ).result
        total = result.extra["rotor_thrust_n"][-1000:, 0].sum(axis=1).mean()
        assert total == pytest.approx(weight, rel=2e-3), lag


def test_the_python_loop_carries_the_rotor_speeds_through_step(robot):
    # the Python loop calls the plant's step with the (Q, V, W) state: the compiled loop's bits
    scenario = dataclasses.replace(
        load_scenario("paper-exp1"), duration_s=0.7, rotor_dynamics=RotorDynamics(0.02, 0.03)
    )
    results = []
    for engine in ("compiled", "python"):
        plant = make_plant("vehicle", scenario, [0], robot=robot)
        law = make_law(plant, NFTSMC(), scenario.timing)
        x0, v0 = scenario.initial_state(1)
        results.append(
            run_closed_loop(
                plant, law, FiniteTimeObserver(), x0, v0, scenario.target(1),
                LoopTiming(scenario.duration_s, scenario.dt_s), engine=engine,
            )
        )  # fmt: skip
    a, b = results
    for name in LOGGED:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(a.extra["rotor_thrust_n"], a.extra["rotor_thrust_cmd_n"])


def test_the_rotor_dynamics_table_round_trips_and_bad_values_are_refused():
    text = scenario_toml(load_scenario("paper-exp1")) + (
        "\n[rotor_dynamics]\ntime_constant_up_s = 0.0125\ntime_constant_down_s = 0.025\n"
        "slew_rad_s2 = 8000.0\n"
    )
    scenario = parse_scenario(tomllib.loads(text), "mine.toml")
    assert scenario.rotor_dynamics == RotorDynamics(0.0125, 0.025, slew_rad_s2=8000.0)
    again = parse_scenario(tomllib.loads(scenario_toml(scenario)), "again.toml")
    assert again == scenario
    assert "rotor_dynamics" not in scenario_toml(load_scenario("paper-exp1"))
    for bad, message in (
        ("time_constant_up_s = -0.01\ntime_constant_down_s = 0.02", "time_constant_up_s = -0.01"),
        ("time_constant_up_s = 0.01", "needs time_constant_down_s"),
        ("time_constant_up_s = 0.01\ntime_constant_down_s = 0.02\nlag = 1", "unknown key"),
        (
            "time_constant_up_s = 0.01\ntime_constant_down_s = 0.02\nspeed_min_rad_s = 900.0",
            "speed_min_rad_s = 900.0 must be below speed_max_rad_s",
        ),
    ):
        broken = scenario_toml(load_scenario("paper-exp1")) + f"\n[rotor_dynamics]\n{bad}\n"
        with pytest.raises(ScenarioError, match=message):
            parse_scenario(tomllib.loads(broken), "bad.toml")
