"""Scenario facts in words, for report prose: read from a scenario document (the ``[scenario]``
table of a run spec, or ``fidelity.json``'s ``scenarios``), never from literals."""

from __future__ import annotations

import math
from typing import Any

from aero_pin.params import CHANNELS


def _values(value: Any) -> list[float]:
    return [float(v) for v in value] if isinstance(value, list) else [float(value)] * 6


COUNT_WORDS = {2: "two", 3: "three", 4: "four", 5: "five", 6: "six", 8: "eight", 12: "twelve"}
"""How a count of channels or rotors reads in prose (other counts as digits)."""


def _where(values: list[float], acts_on: str) -> str:
    """``"0.9 on all six channels"`` or ``"0.7 on rotor 3"``-style text (any rotor count)."""
    names = CHANNELS if acts_on == "channels" else [f"rotor {k + 1}" for k in range(len(values))]
    every = f"all {COUNT_WORDS.get(len(values), str(len(values)))} {acts_on}"
    if len(set(values)) == 1:
        return f"{values[0]:g} on {every}"
    changed = [f"{v:g} on {n}" for v, n in zip(values, names, strict=True) if v != 1.0]
    return ", ".join(changed) or f"1 on {every}"


def fault_text(doc: dict) -> str:
    """The fault of a scenario document in one phrase."""
    fault = doc["fault"]
    acts_on, reading = fault["acts_on"], fault["reading"]
    parts = []
    for entry in fault["schedules"]:
        kind = entry["kind"]
        if kind == "step":
            after = _values(entry["rho_after"])
            parts.append(f"effectiveness {_where(after, acts_on)} from {entry['t_step_s']:g} s")
        elif kind == "constant":
            parts.append(f"constant effectiveness {_where(_values(entry['rho']), acts_on)}")
        elif kind == "paper":
            parts.append("the time-varying faults of eqs. (38)-(39)")
        else:
            onsets = sorted({t for t in _values(entry["onset_s"]) if math.isfinite(t)})
            parts.append(
                "sinusoidal effectiveness from " + ", ".join(f"{t:g}" for t in onsets) + " s"
            )
    if not parts:
        return "no fault"
    return " times ".join(parts) + f" ({reading} reading)"


def motion_text(doc: dict) -> str:
    """Where a scenario document starts and where it flies to, on x, y, z and pitch:
    ``"from (0, 0.2, 0.2) m, pitch -0.1 rad to (0.4, 0.4, 0) m, pitch 0 rad"``."""

    def where(position: list[float]) -> str:
        xyz = ", ".join(f"{p:g}" for p in position[:3])
        return f"({xyz}) m, pitch {position[4]:g} rad"

    start, target = doc["initial"]["position"], doc["target"]["position"]
    return f"from {where(start)} to {where(target)}"


def arm_text(doc: dict) -> str:
    """The scripted arm motion of a scenario document."""
    motion = doc["arm_motion"]
    q0 = ", ".join(f"{math.degrees(q):.0f}" for q in motion["q0_rad"])
    qf = ", ".join(f"{math.degrees(q):.0f}" for q in motion["qf_rad"])
    start, end = motion["start_s"], motion["start_s"] + motion["duration_s"]
    return f"cycloid from [{q0}] deg to [{qf}] deg, {start:g} s to {end:g} s"


def lumped_text(doc: dict) -> str:
    """The lumped arm term of a scenario document."""
    term = doc["arm_term"]
    if term["reading"] == "none":
        return "no lumped arm term"
    return (
        f"d_tau = {term['amplitude']:g} cos(pi t / 3) on [{term['start_s']:g}, "
        f"{term['end_s']:g}] s on pitch ({term['reading']} reading)"
    )


def noise_text(doc: dict) -> str:
    """The noise of a scenario document."""
    bound = _values(doc["noise"]["bound"])
    if not any(bound):
        return "no noise"
    level = f"{bound[0]:g}" if len(set(bound)) == 1 else "/".join(f"{b:g}" for b in bound)
    return f"bounded uniform noise D = {level}, held at {doc['noise']['rate_hz']:g} Hz"
