"""The cascade's vehicle model: what the observer is told against its closed form, the
bandwidth rule against its formula, and the shipped controller on a lagging, late vehicle."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

from aero_pin.analysis.motor_lag import scenarios
from aero_pin.control import make_controller
from aero_pin.control.gains import NFTSMCGains, SMCGains
from aero_pin.control.sizing import sized_controller
from aero_pin.control.vehicle_model import (
    ATTITUDE_TOLERANCE_RAD,
    PHASE_MARGIN_RAD,
    SMALLEST_TIME_SCALE,
    VehicleModel,
    attitude_rate_rad_s,
    phase_left_rad,
    vehicle_margin,
    vehicle_time_scale,
)
from aero_pin.exceptions import ConfigError, SimulationDiverged, VehicleMarginWarning
from aero_pin.kernels import cascade as kernels
from aero_pin.kernels import told_input
from aero_pin.observers import FiniteTimeObserver
from aero_pin.plants.factory import make_plant
from aero_pin.scenarios import load_scenario
from aero_pin.sim.loop import LoopTiming, run_closed_loop
from aero_pin.sim.runner import make_law
from aero_pin.sim.spec import run_spec
from aero_pin.vehicle.rotor_dynamics import RotorDynamics
from aero_pin.vehicle.sensing import Sensing

DT = 0.001


def _constants(tau_s: float, delay: int) -> np.ndarray:
    """A hexarotor-shaped constant block whose U_z row sums the thrusts (torque rows 0)."""
    n = 6
    rows = np.zeros((4, n))
    rows[0] = 1.0
    row = told_input.vehicle_row(tau_s, delay, DT)
    return kernels.pack_constants(
        np.full((n, 4), 0.1), rows, np.zeros(n), np.full(n, 15.0), 90.0, DT, 0.5, None, row
    )


@pytest.mark.parametrize("delay", [0, 1, 7])
def test_the_observer_is_told_the_lagged_command_exactly_d_periods_late(delay):
    # command A at k = 0 (the model starts there), then B: the model is the first-order
    # lag's exact samples B + (A - B) exp(-k dt / tau), and what is told after sample k is
    # the model of sample k - d (of sample 0 before that)
    tau, a, b = 0.05, 2.0, 3.0
    c = _constants(tau, delay)
    told = np.zeros((told_input.told_slots(c), 1, 6))
    level = np.zeros((1, 6))  # level attitude: U_z is along world z
    out = np.empty((1, 6))
    seen = []
    for k in range(40):
        thrusts = np.full((1, 6), a if k == 0 else b)
        told_input.told_into(c, k, False, level, level, thrusts, told, out)
        seen.append(out[0, 2])
    model = [6 * a] + [6 * (b + (a - b) * math.exp(-k * DT / tau)) for k in range(1, 40)]
    expected = [model[max(k - delay, 0)] for k in range(40)]
    np.testing.assert_allclose(seen, expected, rtol=1e-13)
    assert seen[delay + 1] > seen[delay]  # the step arrives d periods late, not earlier


def test_at_tau_the_told_input_has_covered_63_percent_of_a_step():
    tau = 0.02
    c = _constants(tau, 0)
    told = np.zeros((told_input.told_slots(c), 1, 6))
    level, out = np.zeros((1, 6)), np.empty((1, 6))
    told_input.told_into(c, 0, False, level, level, np.zeros((1, 6)), told, out)
    for k in range(1, round(tau / DT) + 1):
        told_input.told_into(c, k, False, level, level, np.ones((1, 6)), told, out)
    # the step is applied from sample 1: at sample 1 + tau/dt - 1 the lag has run tau
    assert out[0, 2] / 6.0 == pytest.approx(1.0 - math.exp(-1.0), rel=1e-12)


def test_a_record_of_the_wrong_shape_is_refused():
    c = _constants(0.05, 3)
    level = np.zeros((1, 6))
    with pytest.raises(Exception, match="told-input record"):
        told_input.told_into(c, 0, False, level, level, np.ones((1, 6)), np.zeros((2, 1, 6)), level)


def test_the_phase_lag_and_the_time_scale_meet_their_formulas():
    vehicle = VehicleModel(0.04, 0.06, 0.01, 0.004)
    omega = 12.0
    tau, hold = 0.06, 0.01 + 0.002 + 0.0005
    assert vehicle.phase_lag_rad(omega, DT) == pytest.approx(
        math.atan(omega * tau) + omega * hold, rel=1e-15
    )
    assert vehicle.actuator_time_constant_s == pytest.approx(0.05)
    scale = vehicle_time_scale(vehicle, 40.0, DT)
    assert scale < 1.0
    assert phase_left_rad(vehicle, scale * 40.0, DT) == pytest.approx(PHASE_MARGIN_RAD, abs=1e-8)
    assert vehicle_time_scale(vehicle, 1.0, DT) == 1.0  # a slow loop keeps its speed


def test_the_attitude_rates_are_the_reaching_laws_at_the_tolerance():
    nftsmc = NFTSMCGains.paper_table2()
    # Table 2's attitude rows: k = 3.25, alpha = 0.65, eta + zeta = 0.95
    expected = 3.25 * ATTITUDE_TOLERANCE_RAD ** (0.65 - 1.0) / 0.95
    assert attitude_rate_rad_s(nftsmc) == pytest.approx(expected, rel=1e-12)
    smc = SMCGains.default()
    rows = [3, 4, 5]
    s = smc.c[rows] * ATTITUDE_TOLERANCE_RAD
    assert attitude_rate_rad_s(smc) == pytest.approx(
        float(np.max(smc.eps_sw[rows] / s + smc.k_p[rows]))
    )
    assert attitude_rate_rad_s(object()) is None


def test_the_rule_slows_only_the_attitude_channels_and_only_when_it_must(robot):
    plain = sized_controller("nftsmc", robot)
    for vehicle in (VehicleModel(0.0125, 0.025), VehicleModel(0.05, 0.05)):
        assert sized_controller("nftsmc", robot, vehicle, DT).gains == plain.gains
    px4_like = VehicleModel(0.05, 0.05, 0.01)
    margin = vehicle_margin(plain.gains, px4_like, DT, resize=True)
    assert margin.phase_margin_rad < PHASE_MARGIN_RAD < 1.0 + margin.scaled_phase_margin_rad
    assert margin.holds and SMALLEST_TIME_SCALE < margin.time_scale < 1.0
    slowed = sized_controller("nftsmc", robot, px4_like, DT).gains
    np.testing.assert_array_equal(slowed.k[:3], plain.gains.k[:3])
    np.testing.assert_allclose(slowed.k[3:], plain.gains.k[3:] * margin.time_scale**2)


def test_a_vehicle_the_rule_cannot_keep_a_margin_on_is_said_at_spec_time(robot):
    scenario = dataclasses.replace(
        load_scenario("paper-exp1"), rotor_dynamics=RotorDynamics(0.15, 0.15)
    )
    with pytest.warns(VehicleMarginWarning, match=r"keeps 37.6 deg.* 150 ms.* asks for 45"):
        run_spec(scenario, "vehicle", "nftsmc", "fto", robot=robot)
    with pytest.warns(VehicleMarginWarning, match=r"keeps 20.8 deg"):  # given gains: as given
        run_spec(scenario, "vehicle", make_controller("nftsmc"), "fto", robot=robot)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the same controller on its ideal vehicle: silent
        run_spec(load_scenario("paper-exp1"), "vehicle", "nftsmc", "fto", robot=robot)


def test_bad_vehicle_values_are_refused():
    with pytest.raises(ConfigError, match=r"rotor_time_constant_up_s = -0.01"):
        VehicleModel(-0.01)
    with pytest.raises(ConfigError, match="not a number"):
        VehicleModel(sensing_delay_s="x")  # type: ignore[arg-type]


def _hover_swing(lag_s: float, delay_s: float):
    """The motor-lag study's hover after an arm swing at 1 s (no fault or noise), 4 s."""
    return dataclasses.replace(
        scenarios()["hover-swing"],
        duration_s=4.0,
        rotor_dynamics=RotorDynamics(lag_s, lag_s),
        sensing=Sensing(delay_s=delay_s),
    )


def test_told_the_model_the_shipped_cascade_holds_a_50_ms_lag_and_10_ms_delay(robot):
    # the same controller and observer with the observer told the commanded thrusts loses
    # the vehicle; told the modelled input it holds the hover after the swing
    scenario = _hover_swing(0.05, 0.01)
    controller = sized_controller("nftsmc", robot, VehicleModel.of(scenario), DT)
    results = {}
    for knows in (True, False):
        plant = make_plant("vehicle", scenario, [0], robot=robot)
        law = make_law(plant, controller, scenario.timing)
        if not knows:
            law = type(law)(
                controller, robot.allocation, robot.thrust_limits_n, scenario.timing,
                input_gain=plant.nominal.input_gain, gravity_m_s2=plant.nominal.gravity_m_s2,
            )  # fmt: skip
        x0, v0 = scenario.initial_state(1)
        try:
            results[knows] = run_closed_loop(
                plant, law, FiniteTimeObserver(), x0, v0, scenario.target(1),
                LoopTiming(scenario.duration_s, scenario.dt_s),
            )  # fmt: skip
        except SimulationDiverged as lost:
            results[knows] = lost.partial
    held, blind = results[True], results[False]
    late = held.t_s >= 3.0
    error = np.linalg.norm(held.x[late, 0, :3] - held.target[:, :3], axis=1)
    assert held.complete and error.max() < 0.01
    assert np.ptp(held.x[late, 0, 4]) < 0.01  # pitch peak to peak [rad]
    blind_late = blind.t_s >= 3.0
    assert not blind.complete or np.ptp(blind.x[blind_late, 0, 4]) > 10 * np.ptp(held.x[late, 0, 4])
