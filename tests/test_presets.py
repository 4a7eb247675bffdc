"""Vehicle presets: a scenario that names one gets its tables, its own keys win, an unknown
name is refused with the list, the scenario is written back and read the same, and
``aero-pin presets`` lists them."""

from __future__ import annotations

import math
import tomllib

import pytest

from aero_pin.exceptions import ScenarioError
from aero_pin.scenarios import load_scenario
from aero_pin.scenarios.document import scenario_toml
from aero_pin.scenarios.loader import parse_scenario
from aero_pin.vehicle.presets import PRESETS, preset_tables
from aero_pin.vehicle.rotor_dynamics import RotorDynamics


def _parse(top: str, tables: str = ""):
    """paper-exp1 with the top-level line ``top`` and the ``tables`` after it."""
    text = scenario_toml(load_scenario("paper-exp1"))
    return parse_scenario(tomllib.loads(top + "\n" + text + "\n" + tables), "mine.toml")


def test_a_named_preset_fills_the_vehicle_tables_and_the_scenario_overrides_key_by_key():
    firefly = _parse('preset = "rotors-firefly"')
    assert firefly.preset == "rotors-firefly"
    assert firefly.rotor_dynamics == RotorDynamics(0.0125, 0.025, speed_max_rad_s=838.0)
    # the ADIS16448's 2 x 35 deg/h/sqrt(Hz) at a 1 kHz rate
    assert firefly.sensing.rate_noise_rad_s == pytest.approx(
        2 * 35 / 3600 / 180 * math.pi * math.sqrt(1000.0), rel=1e-12
    )
    mine = _parse('preset = "rotors-firefly"', "[rotor_dynamics]\ntime_constant_down_s = 0.04\n")
    assert mine.rotor_dynamics.time_constant_up_s == 0.0125  # the preset's
    assert mine.rotor_dynamics.time_constant_down_s == 0.04  # the scenario's own
    assert _parse('preset = "px4-sih"').rotor_dynamics == RotorDynamics(0.05, 0.05)
    ideal = _parse('preset = "ideal"')
    assert ideal.rotor_dynamics is None and ideal.sensing is None


def test_a_preset_scenario_is_written_back_and_read_the_same():
    mine = _parse('preset = "rotors-firefly"', "[rotor_dynamics]\ntime_constant_down_s = 0.04\n")
    again = parse_scenario(tomllib.loads(scenario_toml(mine)), "again.toml")
    assert again == mine


def test_an_unknown_preset_is_refused_with_the_valid_names():
    with pytest.raises(ScenarioError, match="unknown preset 'px5'; valid presets: ideal, px4-sih"):
        _parse('preset = "px5"')
    assert preset_tables("px4-sih") is not preset_tables("px4-sih")  # copies


def test_presets_lists_every_preset_with_its_values(cli):
    done = cli("presets")
    assert done.returncode == 0
    for name in PRESETS:
        assert f"{name}: " in done.stdout
    assert "time_constant_up_s = 0.05" in done.stdout


def test_the_borinot_preset_flies_borinot_with_its_motor_model_and_arm_limit():
    from aero_pin import load_borinot
    from aero_pin.sim.runner import run_scenario

    borinot = _parse('preset = "borinot"')
    assert borinot.rotor_dynamics == RotorDynamics(
        0.005, 0.005, speed_max_rad_s=2236.0, thrust_coeff_n_s2=3.847e-6
    )
    assert borinot.aero.rotor_drag_coeff_n_s2_m == 0.000175
    assert borinot.arm_servo.torque_max_n_m == 2.5
    short = parse_scenario(
        tomllib.loads(scenario_toml(borinot).replace("duration_s = 20.0", "duration_s = 1.0")),
        "short.toml",
    )
    result = run_scenario(short, plant="vehicle", robot=load_borinot()).result
    assert result.complete
    assert (result.extra["rotor_thrust_n"] <= 3.847e-6 * 2236.0**2 * (1 + 1e-9)).all()
    assert (abs(result.extra["arm_torque_n_m"]) <= 2.5 * (1 + 1e-12)).all()
