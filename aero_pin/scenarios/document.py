"""A :class:`~aero_pin.scenarios.schema.Scenario` written back as the TOML document it reads from.

``parse_scenario(scenario_document(s)) == s`` for every scenario (a test checks it on the
shipped ones and on user-shaped ones): this is how a run spec stores its scenario, every
value, so that a result never depends on a scenario file or a scenario name again. Angles of
the arm motion are written in radians (``q0_rad``), which round-trips exactly.
"""

from __future__ import annotations

from typing import Any

import tomli_w

from aero_pin.disturbances import (
    ConstantEffectiveness,
    EffectivenessSchedule,
    NoFault,
    PaperFaultSchedule,
    ProductEffectiveness,
    SinusoidalEffectiveness,
    StepEffectiveness,
)
from aero_pin.exceptions import ConfigError
from aero_pin.scenarios.schema import Scenario

_SCHEDULE_KEYS: dict[type, tuple[str, tuple[str, ...]]] = {
    ConstantEffectiveness: ("constant", ("rho",)),
    StepEffectiveness: ("step", ("t_step_s", "rho_after", "rho_before")),
    SinusoidalEffectiveness: (
        "sinusoid",
        ("omega_rad_s", "onset_s", "offset", "sin_amplitude", "cos_amplitude"),
    ),
}


def _plain(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return [float(v) for v in value]
    return float(value)


def _schedule_entries(schedule: EffectivenessSchedule) -> list[dict[str, Any]]:
    if isinstance(schedule, NoFault):
        return []
    if isinstance(schedule, ProductEffectiveness):
        return [entry for factor in schedule.factors for entry in _schedule_entries(factor)]
    if type(schedule) is PaperFaultSchedule and schedule == PaperFaultSchedule():
        return [{"kind": "paper"}]
    for cls, (kind, keys) in _SCHEDULE_KEYS.items():
        if isinstance(schedule, cls):
            return [{"kind": kind, **{key: _plain(getattr(schedule, key)) for key in keys}}]
    raise ConfigError(
        f"fault schedule {type(schedule).__name__} cannot be written to a scenario document; "
        "scenario files know: paper, constant, step, sinusoid"
    )


def scenario_document(scenario: Scenario) -> dict[str, Any]:
    """The TOML document (as a dict) that :func:`~aero_pin.scenarios.parse_scenario` reads
    back to ``scenario``."""
    motion = scenario.arm_motion
    return {
        "name": scenario.name,
        "description": scenario.description,
        "duration_s": float(scenario.duration_s),
        "control_rate_hz": float(scenario.control_rate_hz),
        "seed": int(scenario.seed),
        "initial": {"position": _plain(scenario.x0), "velocity": _plain(scenario.v0)},
        "target": {"position": _plain(scenario.xd)},
        "fault": {
            "reading": scenario.fault_reading.value,
            "acts_on": scenario.fault_acts_on.value,
            "schedules": _schedule_entries(scenario.fault_schedule),
        },
        "noise": {
            "bound": _plain(scenario.noise_bound),
            "rate_hz": float(scenario.noise_rate_hz),
        },
        "arm_term": {
            "reading": scenario.arm_term or "none",
            "amplitude": float(scenario.arm_term_amplitude),
            "start_s": float(scenario.arm_term_start_s),
            "end_s": float(scenario.arm_term_end_s),
        },
        "arm_motion": {
            "q0_rad": _plain(motion.q0_rad),
            "qf_rad": _plain(motion.qf_rad),
            "start_s": float(motion.start_s),
            "duration_s": float(motion.duration_s),
            "fit": scenario.arm_motion_fit,
        },
    }


def scenario_toml(scenario: Scenario) -> str:
    """:func:`scenario_document` as TOML text (a file ``aero-pin simulate`` runs as it is)."""
    header = f"# aero_pin scenario {scenario.name!r}, every value written out\n"
    return header + tomli_w.dumps(scenario_document(scenario))
