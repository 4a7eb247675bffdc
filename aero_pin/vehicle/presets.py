"""Named, sourced vehicle presets: ``preset = "..."`` in a scenario, ``aero-pin presets``.

A preset is a set of the vehicle plant's tables (``[rotor_dynamics]``, ``[sensing]``,
``[wind]``, ``[aero]``). A scenario that names one gets its tables, and any table the
scenario gives itself overrides the preset's key by key. Every value names its source.

Presets:

* ``ideal``: the paper's vehicle: thrust as commanded, the true state, still air.
* ``px4-sih``: PX4's SIH simulator's multirotor: the thrust time constant ``SIH_T_TAU`` =
  0.05 s (PX4-Autopilot, ``src/modules/simulation/simulator_sih/sih_params.yaml``). SIH adds
  no transport delay and no sensor noise of its own to the rotor model, and its drag is
  linear (``SIH_KDV``), which the quadratic body drag here cannot express: left out.
* ``rotors-firefly``: the RotorS Firefly hexarotor (rotors_simulator,
  ``rotors_description/urdf/firefly.xacro`` and ``gazebo_motor_model.h``): time constants
  12.5 ms up and 25 ms down and ``max_rot_velocity`` 838 rad/s (its ``motor_constant``,
  8.54858e-06 N s^2/rad^2, makes 6.0 N at that speed, too little for a heavier robot: k_f
  is left to come from the robot's own ``thrust_max_n`` at the top speed); its ADIS16448 IMU
  model (``gazebo_imu_plugin.h``): gyro
  noise density 2 x 35 deg/h/sqrt(Hz) = 3.394e-4 rad/s/sqrt(Hz), i.e. 0.0107 rad/s per sample
  at a 1 kHz control rate, and its gyro random walk 2 x 4 deg/h/sqrt(Hz) = 3.879e-5
  rad/s/sqrt(s) as the bias walk; its rotor drag, ``rotor_drag_coefficient`` = 8.06428e-05
  N s^2/m (``firefly.xacro``, applied as ``-|w| c v_perp`` in ``gazebo_motor_model.cpp``).

* ``borinot``: the Borinot hexarotor as its own simulation model has it (hidro_robots,
  ``robots/common/xacro/multicopter.xacro``, the ``gazebo_motor_model`` parameters of its
  rotors): time constants 5 ms up and down, ``maxRotVelocity`` 2236 rad/s, ``motorConstant``
  3.847e-06 N s^2/rad^2 (19.2 N at the top speed), ``rotorDragCoefficient`` 0.000175; and its
  arm's joint torque limit, 2.5 N m (the ``effort`` of both arm joints in example-robot-data's
  ``borinot_flying_arm_2.urdf``). That model gives no sensor; the state is the true one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from aero_pin.exceptions import UnknownNameError

_ADIS_GYRO_NOISE_DENSITY = 2.0 * 35.0 / 3600.0 / 180.0 * math.pi
"""[rad/s/sqrt(Hz)]: RotorS gazebo_imu_plugin.h, ADIS16448 default."""
_ADIS_GYRO_RANDOM_WALK = 2.0 * 4.0 / 3600.0 / 180.0 * math.pi
"""[rad/s^2/sqrt(Hz)] = [rad/s/sqrt(s)]: RotorS gazebo_imu_plugin.h, ADIS16448 default."""
_RATE_HZ = 1000.0
"""The control rate the per-sample noise is stated for [Hz] (the paper scenarios')."""

PRESETS: dict[str, dict[str, Any]] = {
    "ideal": {
        "description": "the paper's vehicle: thrust as commanded, the true state, still air",
        "tables": {},
    },
    "px4-sih": {
        "description": "PX4 SIH multirotor: a 50 ms thrust time constant (SIH_T_TAU)",
        "tables": {
            "rotor_dynamics": {"time_constant_up_s": 0.05, "time_constant_down_s": 0.05},
        },
    },
    "rotors-firefly": {
        "description": "RotorS Firefly hexarotor: its motor model, rotor drag and ADIS16448 gyro",
        "tables": {
            "rotor_dynamics": {
                "time_constant_up_s": 0.0125,
                "time_constant_down_s": 0.025,
                "speed_max_rad_s": 838.0,
            },
            "sensing": {
                "rate_noise_rad_s": _ADIS_GYRO_NOISE_DENSITY * math.sqrt(_RATE_HZ),
                "gyro_bias_walk_rad_s_sqrt_s": _ADIS_GYRO_RANDOM_WALK,
            },
            # rotors_simulator firefly.xacro rotor_drag_coefficient [N s^2/m]
            "aero": {"rotor_drag_coeff_n_s2_m": 8.06428e-05},
        },
    },
    "borinot": {
        "description": "Borinot hexarotor: its simulation model's motors and its arm's limit",
        "tables": {
            "rotor_dynamics": {
                "time_constant_up_s": 0.005,
                "time_constant_down_s": 0.005,
                "speed_max_rad_s": 2236.0,
                "thrust_coeff_n_s2": 3.847e-6,
            },
            "aero": {"rotor_drag_coeff_n_s2_m": 0.000175},
            "arm_servo": {"torque_max_n_m": 2.5},
        },
    },
}
"""Preset name -> its one-line description and its tables (module docstring)."""

EFFECT_TABLES = ("rotor_dynamics", "sensing", "wind", "aero", "arm_servo")
"""The tables a preset may fill."""


def preset_tables(name: object) -> dict[str, dict[str, Any]]:
    """The tables of preset ``name`` (copies).

    Raises:
        UnknownNameError: "unknown preset 'x'; valid presets: ideal, px4-sih, ...".
    """
    if not isinstance(name, str) or name not in PRESETS:
        raise UnknownNameError(f"unknown preset {name!r}; valid presets: {', '.join(PRESETS)}")
    return {key: dict(table) for key, table in PRESETS[name]["tables"].items()}


def with_preset(document: Mapping[str, Any]) -> dict[str, Any]:
    """A scenario document with its ``preset``'s tables merged under its own (the scenario's
    keys win, key by key); a document without ``preset`` is returned as it is."""
    if "preset" not in document:
        return dict(document)
    merged = dict(document)
    for key, table in preset_tables(document["preset"]).items():
        own = document.get(key, {})
        merged[key] = {**table, **own} if isinstance(own, Mapping) else own
    return merged


def with_vehicle_preset(scenario: Any, name: str) -> Any:
    """``scenario`` (a :class:`~aero_pin.scenarios.Scenario`) with preset ``name``'s tables
    under its own (the scenario's keys win, key by key, as in a scenario file).

    Raises:
        UnknownNameError: an unknown preset (its one-line message lists the valid ones).
    """
    from aero_pin.scenarios.document import scenario_document
    from aero_pin.scenarios.loader import parse_scenario

    preset_tables(name)  # refuse an unknown name with the presets' own message
    document = scenario_document(scenario) | {"preset": name}
    return parse_scenario(document, source=f"{scenario.name} with preset {name!r}")


def describe() -> str:
    """Every preset with its tables, one block each."""
    blocks = []
    for name, preset in PRESETS.items():
        lines = [f"{name}: {preset['description']}"]
        for table, values in preset["tables"].items():
            shown = ", ".join(f"{key} = {value:.6g}" for key, value in values.items())
            lines.append(f"    [{table}] {shown}")
        if not preset["tables"]:
            lines.append("    (no effect: the multibody plant's vehicle)")
        blocks.append("\n".join(lines))
    return "\n".join(blocks) + "\n\nSources: aero_pin/vehicle/presets.py (each value's origin)."
