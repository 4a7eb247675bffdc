"""The sweep table as the sweep reports read it: column names, names in words, readers.

A row of the table (``sweep.json``) holds a point's axis values under their dotted names
(``robot.arm.mass_fraction``) and its metrics under ``<pair>.<plant>.<metric>`` columns
(:mod:`aero_pin.sweep.points`).
"""

from __future__ import annotations

from collections.abc import Sequence

from aero_pin.sweep.points import pair_label

MASS = "robot.arm.mass_fraction"
"""Axis: the arm's share of the total mass."""
DURATION = "scenario.arm_motion.duration_s"
"""Axis: the arm motion's duration [s]."""
MOUNT = "robot.arm.mount_below_com_m"
"""Axis: the arm mount's offset below the airframe's CoM [m]."""
ROTORS, LOSS, ONSET = "fault.rotors", "fault.loss_fraction", "fault.onset_s"
"""Axes of the fault envelope: the faulty rotor set ("1", "1+2"), its loss of effectiveness
(0-1) and the fault's onset [s]."""

PAIR_NAMES = {"nftsmc + fto": "NFTSMC + FTO", "smc + none": "SMC (no observer)"}
"""Controller + observer pairs, as the reports name them (in the reports' order)."""
LUMPED_NAMES = {
    "arm-ignored": "arm ignored (mass at the CoM)",
    "pitch-exact": "exact pitch moment of the planned motion",
    "paper-dtau": "the paper's d_tau",
}
"""The validity map's lumped plants, as the reports name them."""


def pair_name(pair: str) -> str:
    """The pair as the reports name it."""
    return PAIR_NAMES.get(pair, pair)


def percent(x: float | None) -> str:
    """A fraction as a percentage ("-" for None)."""
    return "-" if x is None else f"{100 * x:.3g} %"


def millimetres(x: float | None) -> str:
    """A length [m] in mm ("-" for None)."""
    return "-" if x is None else f"{1e3 * x:.3g} mm"


def milliradians(x: float | None) -> str:
    """An angle [rad] in mrad ("-" for None)."""
    return "-" if x is None else f"{1e3 * x:.3g} mrad"


def axis_values(rows: Sequence[dict], name: str) -> list:
    """The distinct values of column ``name`` in the table, sorted."""
    return sorted({r[name] for r in rows if r.get(name) is not None})


def ok_rows(rows: Sequence[dict]) -> list[dict]:
    """The rows of the points that completed."""
    return [r for r in rows if r["status"] == "ok"]


def pair_from_label(label: str) -> str:
    """The pair of a column prefix (``"nftsmc+fto"`` -> ``"nftsmc + fto"``)."""
    return next((p for p in PAIR_NAMES if pair_label(p) == label), label)


def onset_of(row: dict, default: float | None) -> float | None:
    """The row's fault onset [s]: its axis value, or ``default`` when onset is not an axis."""
    return row.get(ONSET, default)
