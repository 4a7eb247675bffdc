"""A :class:`~aero_pin.scenarios.schema.Scenario` written back as the TOML document it reads from.

``parse_scenario(scenario_document(s)) == s`` for every scenario it writes (a test checks it
on the shipped ones and on user-shaped ones): this is how a run spec stores its scenario,
every value, so that a result never depends on a scenario file or a scenario name again.
Angles of the arm motion are written in radians (``q0_rad``), which round-trips exactly.

Parts are matched by their exact class, never by ``isinstance``: a user's subclass of a
shipped schedule or arm motion may compute anything, and writing it as its base class would
describe another run. Such a part cannot be written as data and is refused (ConfigError,
naming its class), which a run spec does when it is made.
"""

from __future__ import annotations

from typing import Any, cast

import tomli_w

from aero_pin.coupling.arm_motion import CycloidMotion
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

_SINUSOID = ("sinusoid", ("omega_rad_s", "onset_s", "offset", "sin_amplitude", "cos_amplitude"))

_SCHEDULE_KEYS: dict[type, tuple[str, tuple[str, ...]]] = {
    ConstantEffectiveness: ("constant", ("rho",)),
    StepEffectiveness: ("step", ("t_step_s", "rho_after", "rho_before")),
    SinusoidalEffectiveness: _SINUSOID,
    # the paper's schedule with other constants: it only sets the sinusoid's defaults
    PaperFaultSchedule: _SINUSOID,
}
"""Schedule classes (exactly these) written as a ``[[fault.schedules]]`` entry: kind, keys."""


def _plain(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return [float(v) for v in value]
    return float(value)


def _class_path(obj: object) -> str:
    cls = type(obj)
    return f"{cls.__module__}.{cls.__qualname__}"


def _schedule_entries(schedule: EffectivenessSchedule) -> list[dict[str, Any]]:
    cls = type(schedule)
    if cls is NoFault:
        return []
    if cls is ProductEffectiveness:
        factors = cast(ProductEffectiveness, schedule).factors
        return [entry for factor in factors for entry in _schedule_entries(factor)]
    if cls is PaperFaultSchedule and schedule == PaperFaultSchedule():
        return [{"kind": "paper"}]
    if cls in _SCHEDULE_KEYS:
        kind, keys = _SCHEDULE_KEYS[cls]
        return [{"kind": kind, **{key: _plain(getattr(schedule, key)) for key in keys}}]
    raise ConfigError(
        f"fault schedule {_class_path(schedule)} cannot be written as data to a scenario "
        "document (a run spec stores its scenario that way, and a user's subclass may compute "
        "anything); scenario files know the shipped classes themselves: paper, constant, step, "
        "sinusoid, and products of them"
    )


def _arm_motion(motion: CycloidMotion) -> dict[str, Any]:
    if type(motion) is not CycloidMotion:
        raise ConfigError(
            f"arm motion {_class_path(motion)} cannot be written as data to a scenario document "
            "(a user's subclass may compute anything); scenario files know CycloidMotion"
        )
    return {
        "q0_rad": _plain(motion.q0_rad),
        "qf_rad": _plain(motion.qf_rad),
        "start_s": float(motion.start_s),
        "duration_s": float(motion.duration_s),
    }


def scenario_document(scenario: Scenario) -> dict[str, Any]:
    """The TOML document (as a dict) that :func:`~aero_pin.scenarios.parse_scenario` reads
    back to ``scenario``.

    Raises:
        ConfigError: a part that cannot be written as data (a user's subclass of a fault
            schedule or of the arm motion), naming its class.
    """
    document = {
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
        "arm_motion": _arm_motion(scenario.arm_motion) | {"fit": scenario.arm_motion_fit},
    }
    if scenario.preset is not None:  # named for the reader; every table is written out too
        document["preset"] = scenario.preset
    if scenario.rotor_dynamics is not None:  # absent: ideal rotors (the paper's scenarios)
        document["rotor_dynamics"] = scenario.rotor_dynamics.to_table()
    if scenario.sensing is not None:  # absent: the true state (the paper's scenarios)
        document["sensing"] = scenario.sensing.to_table()
    for key in ("wind", "aero", "arm_servo"):  # absent: still air, no drag, the ideal servo
        effect = getattr(scenario, key)
        if effect is not None:
            document[key] = effect.to_table()
    return document


def scenario_toml(scenario: Scenario) -> str:
    """:func:`scenario_document` as TOML text (a file ``aero-pin simulate`` runs as it is)."""
    header = f"# aero_pin scenario {scenario.name!r}, every value written out\n"
    return header + tomli_w.dumps(scenario_document(scenario))
