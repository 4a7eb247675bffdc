"""Reading a :class:`~aero_pin.scenarios.schema.Scenario` from TOML: shipped names or a user file.

Unknown keys are refused with their table and the allowed keys; wrong types, unknown names
and out-of-range values with one line naming the file and the key.

TOML layout (every key optional; defaults are the :class:`Scenario` field defaults)::

    name = "my-run"              # default: the file's stem
    description = "..."
    duration_s = 20.0            # [s]
    control_rate_hz = 1000.0     # [Hz]
    seed = 0                     # default noise seed

    [initial]
    position = [x, y, z, phi, theta, psi]   # [m, m, m, rad, rad, rad]
    velocity = [...]                        # [m/s, rad/s]

    [target]
    position = [...]                        # constant set-point x_d

    [fault]
    reading = "multiplicative"              # or "additive"
    acts_on = "channels"                    # or "rotors": rotor k is entry k - 1
    [[fault.schedules]]                     # the product of all entries
    kind = "step"                           # "paper" | "constant" | "step" | "sinusoid"
    t_step_s = 8.0
    rho_after = 0.9                         # one value or six

    [noise]
    bound = 0.018                           # D_i, one value or six [m/s^2, rad/s^2]
    rate_hz = 100.0

    [arm_term]
    reading = "paper"                       # "paper" | "torque" | "none"
    amplitude = 0.18
    start_s = 8.0
    end_s = 11.0

    [arm_motion]
    q0_deg = [-20.0, -30.0]                 # or q0_rad / qf_rad, in radians
    qf_deg = [20.0, 10.0]
    start_s = 8.0
    duration_s = 3.0
    fit = "first-joints"                    # an arm with another joint count: the listed
                                            # joints drive its first joints, the others
                                            # rest at 0 rad; "exact" refuses it
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, NoReturn

from aero_pin.coupling.arm_motion import ARM_MOTION_FITS, CycloidMotion
from aero_pin.disturbances import (
    ARM_TERM_READINGS,
    ConstantEffectiveness,
    EffectivenessSchedule,
    FaultReading,
    FaultTarget,
    NoFault,
    PaperFaultSchedule,
    ProductEffectiveness,
    SinusoidalEffectiveness,
    StepEffectiveness,
)
from aero_pin.exceptions import (
    ConfigError,
    InputTypeError,
    ModelFileNotFoundError,
    ScenarioError,
    UnknownNameError,
)
from aero_pin.io import load_toml, read_text
from aero_pin.scenarios.schema import Scenario
from aero_pin.vehicle.air import Aero, Wind
from aero_pin.vehicle.arm_servo import ArmServo
from aero_pin.vehicle.presets import with_preset
from aero_pin.vehicle.rotor_dynamics import RotorDynamics
from aero_pin.vehicle.sensing import Sensing

_TABLES: dict[str, tuple[str, ...]] = {
    "initial": ("position", "velocity"),
    "target": ("position",),
    "fault": ("reading", "acts_on", "schedules"),
    "noise": ("bound", "rate_hz"),
    "arm_term": ("reading", "amplitude", "start_s", "end_s"),
    "arm_motion": ("q0_deg", "qf_deg", "q0_rad", "qf_rad", "start_s", "duration_s", "fit"),
    "rotor_dynamics": tuple(f.name for f in dataclasses.fields(RotorDynamics)),
    "sensing": tuple(f.name for f in dataclasses.fields(Sensing)),
    "wind": tuple(f.name for f in dataclasses.fields(Wind)),
    "aero": tuple(f.name for f in dataclasses.fields(Aero)),
    "arm_servo": tuple(f.name for f in dataclasses.fields(ArmServo)),
}
_TOP_KEYS = ("name", "description", "duration_s", "control_rate_hz", "seed", "preset", *_TABLES)
TABLE_KEYS: dict[str, tuple[str, ...]] = dict(_TABLES)
"""A scenario document's tables and the keys each allows."""
TOP_KEYS: tuple[str, ...] = _TOP_KEYS
"""A scenario document's top-level keys (values and tables)."""


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _is_list6(value: Any) -> bool:
    return isinstance(value, list) and len(value) == 6 and all(_is_number(x) for x in value)


@dataclass(frozen=True)
class _Type:
    """An expected TOML value type: its description (for messages) and its test."""

    description: str
    accepts: Callable[[Any], bool]


_NUMBER = _Type("a number", _is_number)
_SEED = _Type(
    "an integer >= 0", lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0
)
_STRING = _Type("a string", lambda v: isinstance(v, str))
_NUMBERS = _Type("a list of numbers", lambda v: isinstance(v, list) and all(map(_is_number, v)))
_LIST6 = _Type("a list of 6 numbers (x, y, z, phi, theta, psi)", _is_list6)
_VECTOR = _Type("a number or a list of 6 numbers", lambda v: _is_number(v) or _is_list6(v))
_ENTRIES = _Type(
    "a number, or a list of 6 numbers (channels) or of one per rotor (4 or more)",
    lambda v: (
        _is_number(v) or (isinstance(v, list) and len(v) >= 4 and all(_is_number(x) for x in v))
    ),
)
"""An effectiveness schedule's entries: one value, six channels, or one per rotor (the
schedule checks that its fields agree, the plant that the count is its rotors')."""

_SCHEDULES: dict[str, tuple[type[EffectivenessSchedule], dict[str, _Type], tuple[str, ...]]] = {
    # kind: (class, {key: type}, required keys); keys are the class's field names
    "paper": (PaperFaultSchedule, {}, ()),
    "constant": (ConstantEffectiveness, {"rho": _ENTRIES}, ("rho",)),
    "step": (
        StepEffectiveness,
        {"t_step_s": _NUMBER, "rho_after": _ENTRIES, "rho_before": _ENTRIES},
        ("t_step_s", "rho_after"),
    ),
    "sinusoid": (
        SinusoidalEffectiveness,
        {
            "omega_rad_s": _NUMBER,
            "onset_s": _ENTRIES,
            "offset": _ENTRIES,
            "sin_amplitude": _ENTRIES,
            "cos_amplitude": _ENTRIES,
        },
        ("omega_rad_s", "onset_s"),
    ),
}


class _Reader:
    """Type-checks one scenario document; every error names the source, table and key."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, message: str) -> NoReturn:
        raise ScenarioError(f"{self.source}: {message}")

    def check_keys(self, table: dict[str, Any], allowed: Sequence[str], where: str) -> None:
        for key in table:
            if key not in allowed:
                self.fail(
                    f"unknown key {key!r} in {where}; allowed keys: "
                    + (", ".join(allowed) or "(none)")
                )

    def table(self, data: dict[str, Any], key: str) -> dict[str, Any]:
        value = data.get(key, {})
        if not isinstance(value, dict):
            self.fail(f"{key} = {value!r} has the wrong type: expected a table [{key}]")
        self.check_keys(value, _TABLES[key], f"[{key}]")
        return value

    def fields(
        self, table: dict[str, Any], where: str, spec: dict[str, tuple[str, _Type]]
    ) -> dict[str, Any]:
        """``{field: value}`` for the keys present; ``spec`` maps key -> (field, type).

        Lists of numbers come back as tuples of floats, numbers as floats (seeds stay int).
        """
        out = {}
        for key, (name, expected) in spec.items():
            if key not in table:
                continue
            value = table[key]
            if not expected.accepts(value):
                self.fail(
                    f"{where} {key} = {value!r} has the wrong type ({type(value).__name__}): "
                    f"expected {expected.description}"
                )
            if isinstance(value, list):
                value = tuple(float(x) for x in value)
            elif isinstance(value, float | int) and expected is not _SEED:
                value = float(value)
            out[name] = value
        return out

    def choice(self, value: str, where: str, valid: Sequence[str]) -> None:
        if value not in valid:
            self.fail(
                f"{where} = {value!r} is not known; valid values: "
                + ", ".join(repr(v) for v in valid)
            )


def _schedules(reader: _Reader, fault: dict[str, Any]) -> EffectivenessSchedule:
    entries = fault.get("schedules", [])
    if not (isinstance(entries, list) and all(isinstance(e, dict) for e in entries)):
        reader.fail(
            f"[fault] schedules = {entries!r} has the wrong type: expected [[fault.schedules]] "
            "tables"
        )
    factors: list[EffectivenessSchedule] = []
    for index, entry in enumerate(entries, start=1):
        where = f"[[fault.schedules]] entry {index}"
        kind = entry.get("kind")
        reader.choice(kind, f"{where} kind", tuple(_SCHEDULES))
        cls, types, required = _SCHEDULES[kind]
        reader.check_keys(entry, ("kind", *types), where)
        missing = [key for key in required if key not in entry]
        if missing:
            reader.fail(f"{where} (kind = {kind!r}) lacks required keys: {', '.join(missing)}")
        kwargs = reader.fields(entry, where, {key: (key, t) for key, t in types.items()})
        try:
            factors.append(cls(**kwargs))
        except ConfigError as err:
            reader.fail(f"{where}: {err}")
    if not factors:
        return NoFault()
    return factors[0] if len(factors) == 1 else ProductEffectiveness(tuple(factors))


def parse_scenario(data: dict[str, Any], source: str = "<scenario>", name: str = "") -> Scenario:
    """A :class:`Scenario` from a parsed TOML document.

    Args:
        data: the document, as ``tomllib`` returns it.
        source: the file or label, quoted in every error message.
        name: the name to use if the document has no ``name`` key.

    Raises:
        ScenarioError: an unknown key (named with its table and the allowed keys), a wrong
            type, an unknown name or a value out of range, one line each.
    """
    reader = _Reader(source)
    reader.check_keys(data, _TOP_KEYS, "the top-level table")
    if "preset" in data:  # its tables under the scenario's own, key by key
        try:
            data = with_preset(data)
        except UnknownNameError as err:
            reader.fail(f"preset: {err}")
    kwargs: dict[str, Any] = {"name": name}
    kwargs |= reader.fields(
        data,
        "top level:",
        {
            "name": ("name", _STRING),
            "description": ("description", _STRING),
            "duration_s": ("duration_s", _NUMBER),
            "control_rate_hz": ("control_rate_hz", _NUMBER),
            "seed": ("seed", _SEED),
            "preset": ("preset", _STRING),
        },
    )
    initial = reader.table(data, "initial")
    kwargs |= reader.fields(
        initial, "[initial]", {"position": ("x0", _LIST6), "velocity": ("v0", _LIST6)}
    )
    kwargs |= reader.fields(reader.table(data, "target"), "[target]", {"position": ("xd", _LIST6)})
    kwargs |= reader.fields(
        reader.table(data, "noise"),
        "[noise]",
        {"bound": ("noise_bound", _VECTOR), "rate_hz": ("noise_rate_hz", _NUMBER)},
    )
    fault = reader.table(data, "fault")
    kwargs |= reader.fields(
        fault,
        "[fault]",
        {"reading": ("fault_reading", _STRING), "acts_on": ("fault_acts_on", _STRING)},
    )
    if "fault_reading" in kwargs:
        reader.choice(kwargs["fault_reading"], "[fault] reading", [r.value for r in FaultReading])
    if "fault_acts_on" in kwargs:
        reader.choice(kwargs["fault_acts_on"], "[fault] acts_on", [r.value for r in FaultTarget])
    kwargs["fault_schedule"] = _schedules(reader, fault)
    arm = reader.fields(
        reader.table(data, "arm_term"),
        "[arm_term]",
        {
            "reading": ("arm_term", _STRING),
            "amplitude": ("arm_term_amplitude", _NUMBER),
            "start_s": ("arm_term_start_s", _NUMBER),
            "end_s": ("arm_term_end_s", _NUMBER),
        },
    )
    if "arm_term" in arm:
        reader.choice(arm["arm_term"], "[arm_term] reading", (*ARM_TERM_READINGS, "none"))
        arm["arm_term"] = None if arm["arm_term"] == "none" else arm["arm_term"]
    kwargs |= arm
    motion_table = reader.table(data, "arm_motion")
    for end in ("q0", "qf"):
        if f"{end}_deg" in motion_table and f"{end}_rad" in motion_table:
            reader.fail(f"[arm_motion] gives both {end}_deg and {end}_rad; give one of them")
    fit = reader.fields(motion_table, "[arm_motion]", {"fit": ("arm_motion_fit", _STRING)})
    if fit:
        reader.choice(fit["arm_motion_fit"], "[arm_motion] fit", ARM_MOTION_FITS)
        kwargs |= fit
    motion = reader.fields(
        motion_table,
        "[arm_motion]",
        {
            "q0_deg": ("q0_deg", _NUMBERS),
            "qf_deg": ("qf_deg", _NUMBERS),
            "q0_rad": ("q0_rad", _NUMBERS),
            "qf_rad": ("qf_rad", _NUMBERS),
            "start_s": ("start_s", _NUMBER),
            "duration_s": ("duration_s", _NUMBER),
        },
    )
    for end in ("q0", "qf"):
        if f"{end}_deg" in motion:
            motion[f"{end}_rad"] = tuple(math.radians(q) for q in motion.pop(f"{end}_deg"))
    try:
        kwargs["arm_motion"] = CycloidMotion(**motion)
    except ConfigError as err:
        reader.fail(f"[arm_motion]: {err}")
    effects: dict[str, Any] = {
        "rotor_dynamics": RotorDynamics,
        "sensing": Sensing,
        "wind": Wind,
        "aero": Aero,
        "arm_servo": ArmServo,
    }
    for key, effect in effects.items():  # the vehicle plant's; absent: off
        if key in data:
            try:
                kwargs[key] = effect.from_table(reader.table(data, key))
            except (ConfigError, TypeError) as err:
                reader.fail(str(err))
    try:
        return Scenario(**kwargs)
    except (ConfigError, UnknownNameError) as err:
        reader.fail(str(err))


def list_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``aero_pin/scenarios/*.toml``."""
    folder = resources.files(__package__)
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_scenario(name_or_path: str | os.PathLike[str]) -> Scenario:
    """A shipped scenario by name (see :func:`list_scenarios`) or a user's TOML file.

    Raises:
        UnknownNameError: a bare name that is neither shipped nor an existing file.
        ModelFileNotFoundError: a path that does not exist.
        ScenarioError: malformed TOML (with tomllib's message), an unknown key, a wrong type
            or a value out of range.
    """
    shipped = list_scenarios()
    if isinstance(name_or_path, str) and name_or_path in shipped:
        source = f"{name_or_path}.toml"
        text = (resources.files(__package__) / source).read_text(encoding="utf-8")
        stem = name_or_path
    else:
        if not isinstance(name_or_path, str | os.PathLike):
            raise InputTypeError(
                f"scenario = {name_or_path!r} ({type(name_or_path).__name__}); give a shipped "
                f"name ({', '.join(shipped)}) or the path of a .toml file"
            )
        path = Path(name_or_path)
        try:
            exists = path.exists()
        except OSError:
            exists = True  # read_text names the error
        if not exists:
            raw = os.fspath(name_or_path)
            if isinstance(name_or_path, str) and os.sep not in raw and path.suffix == "":
                raise UnknownNameError(
                    f"unknown scenario {raw!r}; shipped scenarios: {', '.join(shipped)} "
                    "(or give the path of a .toml file)"
                )
            raise ModelFileNotFoundError(f"scenario file not found: {path}")
        source, stem = str(path), path.stem
        try:
            text = read_text(path, "scenario file")
        except ConfigError as err:  # not UTF-8
            raise ScenarioError(str(err)) from None
    data = load_toml(text, source, ScenarioError)
    return parse_scenario(data, source, stem)
