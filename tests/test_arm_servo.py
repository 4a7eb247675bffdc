"""The vehicle plant's arm servo: a joint started off its reference returns as the
second-order closed form of its bandwidth and damping, and a torque limit holds."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from aero_pin.disturbances import NoFault
from aero_pin.exceptions import ConfigError, ScenarioError
from aero_pin.plants.factory import make_plant
from aero_pin.scenarios import load_scenario
from aero_pin.scenarios.document import scenario_toml
from aero_pin.scenarios.loader import parse_scenario
from aero_pin.sim.runner import run_scenario
from aero_pin.vehicle.arm_servo import ArmServo


@pytest.fixture(scope="module")
def still():
    scenario = load_scenario("paper-exp1")
    return dataclasses.replace(
        scenario, duration_s=0.5, x0=scenario.xd, fault_schedule=NoFault(), arm_term=None,
        noise_bound=(0.0,) * 6, arm_motion=dataclasses.replace(scenario.arm_motion, start_s=100.0),
    )  # fmt: skip


@pytest.mark.parametrize("damping", [1.0, 0.5])
def test_a_joint_off_its_reference_returns_as_the_second_order_closed_form(robot, still, damping):
    w = 40.0
    scenario = dataclasses.replace(still, arm_servo=ArmServo(bandwidth_rad_s=w, damping=damping))
    plant = make_plant("vehicle", scenario, [0], robot=robot)
    state = plant.initial_state(*still.initial_state(1))
    q = state[0].copy()
    e0 = 0.05  # rad: joint 1 starts 50 mrad past its (held) reference
    joint = robot.arm_q_idx[0]
    q[0, joint] += e0
    state = (q, state[1], state[2])
    ref = q[0, joint] - e0
    hover = np.full((1, robot.n_rotors), robot.total_mass_kg * robot.gravity_m_s2 / 6)
    errors = []
    for k in range(100):
        errors.append(state[0][0, joint] - ref)
        state = plant.step(state, k, hover)
    t = np.arange(100) * plant.dt_s
    if damping == 1.0:
        expected = e0 * (1 + w * t) * np.exp(-w * t)
    else:
        wd = w * math.sqrt(1 - damping**2)
        expected = (
            e0 * np.exp(-damping * w * t) * (np.cos(wd * t) + damping * w / wd * np.sin(wd * t))
        )
    np.testing.assert_allclose(errors, expected, atol=2e-7)


def test_a_torque_limit_holds_and_the_arm_falls_behind(robot):
    scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=11.0)
    free = run_scenario(scenario, plant="vehicle", robot=robot).result
    peak = np.abs(free.extra["arm_torque_n_m"][:, 0]).max(axis=0)
    limit = 0.5 * float(peak.max())  # half the torque the swing needs
    limited = dataclasses.replace(scenario, arm_servo=ArmServo(torque_max_n_m=limit))
    result = run_scenario(limited, plant="vehicle", robot=robot).result
    torque = result.extra["arm_torque_n_m"][:, 0]
    assert np.abs(torque).max() <= limit * (1 + 1e-12)
    assert np.sum(np.isclose(np.abs(torque), limit)) > 10  # it was hit
    lag = np.abs(result.extra["q_arm_rad"] - result.extra["q_arm_ref_rad"]).max()
    free_lag = np.abs(free.extra["q_arm_rad"] - free.extra["q_arm_ref_rad"]).max()
    assert lag > 10 * free_lag  # the limited arm falls behind its script
    np.testing.assert_array_equal(free.extra["q_arm_ref_rad"], result.extra["q_arm_ref_rad"])


def test_the_arm_servo_table_round_trips_and_bad_values_are_refused():
    base = scenario_toml(load_scenario("paper-exp1"))
    ok = parse_scenario(
        tomllib.loads(base + "\n[arm_servo]\nbandwidth_rad_s = 30.0\ntorque_max_n_m = 2.0\n"), "ok"
    )
    assert ok.arm_servo == ArmServo(bandwidth_rad_s=30.0, torque_max_n_m=2.0)
    assert parse_scenario(tomllib.loads(scenario_toml(ok)), "again") == ok
    for bad, message in (
        ("damping = 0.0", "damping = 0.0 is not allowed"),
        ("torque_max_n_m = -1.0", "torque_max_n_m = -1.0 is not allowed"),
        ("kp = 3.0", "unknown key"),
    ):
        with pytest.raises(ScenarioError, match=message):
            parse_scenario(tomllib.loads(base + f"\n[arm_servo]\n{bad}\n"), "bad")


def test_the_metrics_say_when_the_torque_limit_was_hit_and_how_far_the_arm_fell_behind(robot):
    from aero_pin.metrics import result_metrics

    scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=11.0)
    free = run_scenario(scenario, plant="vehicle", robot=robot).result
    limit = 0.5 * float(np.abs(free.extra["arm_torque_n_m"][:, 0]).max())
    limited = dataclasses.replace(scenario, arm_servo=ArmServo(torque_max_n_m=limit))
    result = run_scenario(limited, plant="vehicle", robot=robot).result
    servo = result_metrics(result)["arm_servo"]
    torque = result.extra["arm_torque_n_m"][:, 0]
    hit = (np.abs(torque) >= limit * (1 - 1e-9)).any(axis=1)
    assert servo["torque_limit_n_m"] == limit
    assert servo["fraction_at_torque_limit"] == pytest.approx(hit.mean()) and hit.mean() > 0
    lag = np.abs(result.extra["q_arm_rad"] - result.extra["q_arm_ref_rad"])[:, 0].max(axis=0)
    np.testing.assert_allclose(servo["tracking_error_max_rad"], lag)
    assert servo["longest_at_torque_limit_s"] > 0
    free_servo = result_metrics(free)["arm_servo"]
    assert free_servo["torque_limit_n_m"] is None and free_servo["fraction_at_torque_limit"] == 0


def test_a_speed_limit_holds_and_the_joint_nears_it_as_a_first_order_lag(robot):
    # the swing's joints run faster than the limit: the joint speed (finite differences of
    # the logged angles) stays under it, gets within a few per cent of it, and the arm lags
    scenario = dataclasses.replace(load_scenario("paper-exp1"), duration_s=11.0)
    free = run_scenario(scenario, plant="vehicle", robot=robot).result
    t = free.t_s
    speed_free = np.abs(np.diff(free.extra["q_arm_rad"][:, 0], axis=0)) / np.diff(t)[:, None]
    limit = 0.5 * float(speed_free.max())
    limited = dataclasses.replace(scenario, arm_servo=ArmServo(speed_max_rad_s=limit))
    result = run_scenario(limited, plant="vehicle", robot=robot).result
    speed = np.abs(np.diff(result.extra["q_arm_rad"][:, 0], axis=0)) / np.diff(t)[:, None]
    assert speed.max() <= limit * (1 + 1e-3)
    assert speed.max() >= 0.97 * limit
    lag = np.abs(result.extra["q_arm_rad"] - result.extra["q_arm_ref_rad"]).max()
    free_lag = np.abs(free.extra["q_arm_rad"] - free.extra["q_arm_ref_rad"]).max()
    assert lag > 10 * free_lag
    with pytest.raises(ConfigError, match="speed_max_rad_s = -1.0 is not allowed"):
        ArmServo(speed_max_rad_s=-1.0)
