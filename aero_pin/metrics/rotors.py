"""Rotor metrics: which rotors sit at a thrust limit, and for how long.

A rotor is at a limit when its applied thrust is within ``SATURATION_MARGIN_N`` of its lower
or upper thrust limit (``AerialRobot.thrust_limits_n``); the log is
``SimResult.extra["rotor_thrust_n"]`` (n, batch, rotors) [N].
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from aero_pin.sim.result import SimResult

ROTOR_THRUST = "rotor_thrust_n"
"""``SimResult.extra`` signal: the applied rotor thrusts (n, batch, rotors) [N]."""

ROTOR_EFFECTIVENESS = "rotor_effectiveness"
"""``SimResult.extra`` signal: each rotor's effectiveness (n, batch, rotors), 0 = lost."""

SATURATION_MARGIN_N = 1e-6
"""A rotor is at a limit when within this of it [N]."""

ThrustLimits = tuple[np.ndarray, np.ndarray]
"""Per rotor, the lower and upper thrust limits [N] (``AerialRobot.thrust_limits_n``)."""


def at_thrust_limit(thrust_n: np.ndarray, thrust_limits_n: ThrustLimits) -> np.ndarray:
    """Elementwise: ``thrust_n`` [N] (..., rotors) within ``SATURATION_MARGIN_N`` of a limit."""
    low, high = thrust_limits_n
    return (thrust_n <= low + SATURATION_MARGIN_N) | (thrust_n >= high - SATURATION_MARGIN_N)


def pinned_rotors(result: SimResult, thrust_limits_n: ThrustLimits, member: int = 0) -> np.ndarray:
    """(n, rotors): batch member ``member``'s rotor at a thrust limit, among the working
    rotors (effectiveness > 0; all of them when the result logs no effectiveness)."""
    thrust = result.extra[ROTOR_THRUST][:, member, :]
    working = result.extra.get(ROTOR_EFFECTIVENESS)
    working = np.ones_like(thrust, dtype=bool) if working is None else working[:, member, :] > 0
    return at_thrust_limit(thrust, thrust_limits_n) & working


def longest_true_run(flags: np.ndarray) -> int:
    """Length of the longest run of consecutive True in ``flags`` (samples)."""
    best = count = 0
    for f in flags.tolist():
        count = count + 1 if f else 0
        best = max(best, count)
    return best


@dataclass(frozen=True)
class RotorSaturation:
    """How much a run's rotors sat at their thrust limits, over every batch member.

    Attributes:
        fraction_of_samples_saturated: share of the (sample, member) pairs at which some
            rotor is at a limit.
        thrust_min_n: the smallest applied thrust [N].
        thrust_max_n: the largest applied thrust [N].
    """

    fraction_of_samples_saturated: float
    thrust_min_n: float
    thrust_max_n: float

    def as_dict(self) -> dict:
        """Plain JSON-ready values."""
        return asdict(self)


def rotor_saturation(result: SimResult, thrust_limits_n: ThrustLimits) -> RotorSaturation | None:
    """The run's :class:`RotorSaturation`; None when it logs no rotor thrusts (no rotors)."""
    thrust = result.extra.get(ROTOR_THRUST)
    if thrust is None:
        return None
    at_limit = at_thrust_limit(thrust, thrust_limits_n)
    return RotorSaturation(
        fraction_of_samples_saturated=float(np.mean(at_limit.any(axis=2))),
        thrust_min_n=float(thrust.min()),
        thrust_max_n=float(thrust.max()),
    )
