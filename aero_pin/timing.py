"""How long a run lasts and how often it is sampled: the one place the step count is derived.

A :class:`Timing` is declared by the scenario (``duration_s``, ``control_rate_hz``) and
given to every part of a run that needs a period: the plant (its time tables cover exactly
``n_steps`` periods), the cascade law (its filter is discretised at ``dt_s``), the
feed-forwards (sample k is at ``k dt_s``) and the observers (their discretisation). Each
part declares the timing it was built for as ``timing`` (None for a part without a period,
such as a channel controller), and the closed loop checks every declared one against the
run's before it starts (:meth:`Timing.require_period`, :meth:`Timing.require_covers`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from aero_pin.exceptions import ConfigError

WHOLE_STEPS_TOL = 1e-9
"""Relative tolerance on ``duration_s / dt_s`` being a whole number."""


def _positive(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{name} = {value!r} is not allowed: need a number > 0")
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(f"{name} = {value!r} is not allowed: need a finite number > 0")
    return float(value)


@dataclass(frozen=True)
class Timing:
    """Run length and control period.

    Attributes:
        duration_s: run length [s], > 0.
        dt_s: control period [s], in (0, duration_s]; ``duration_s / dt_s`` must be whole.
        n_steps: number of control periods (derived here, once).
    """

    duration_s: float
    dt_s: float
    n_steps: int = field(init=False)

    def __post_init__(self) -> None:
        duration = _positive("duration_s", self.duration_s)
        dt = _positive("dt_s", self.dt_s)
        if dt > duration:
            raise ConfigError(f"dt_s = {dt!r} is not allowed: it must be <= duration_s {duration}")
        steps = duration / dt
        whole = round(steps)
        if abs(steps - whole) > WHOLE_STEPS_TOL * max(1.0, steps):
            raise ConfigError(
                f"duration_s / dt_s = {steps!r} is not allowed: it must be a whole number of "
                "control steps"
            )
        object.__setattr__(self, "duration_s", duration)
        object.__setattr__(self, "dt_s", dt)
        object.__setattr__(self, "n_steps", int(whole))

    @classmethod
    def from_rate(cls, duration_s: float, control_rate_hz: float) -> Timing:
        """The timing of a run of ``duration_s`` [s] sampled at ``control_rate_hz`` [Hz]."""
        return cls(duration_s, 1.0 / _positive("control_rate_hz", control_rate_hz))

    def same_step(self, other: Timing) -> bool:
        """True when both sample at the same period (to rounding of 1 / rate)."""
        return abs(self.dt_s - other.dt_s) <= 1e-12 * self.dt_s

    def require_period(self, part: Timing | None, what: str) -> None:
        """Refuse a part built for another control period than this run's (``part`` None: a
        part without a period, accepted).

        Raises:
            ConfigError: naming both periods, e.g. "the cascade law was built for dt = 0.002 s
                but the run steps at 0.001 s".
        """
        if part is None:
            return
        if not self.same_step(require_timing(part, what)):
            raise ConfigError(
                f"{what} was built for dt = {part.dt_s!r} s but the run steps at "
                f"{self.dt_s!r} s; build it with the run's Timing"
            )

    def require_covers(self, other: Timing, what: str) -> None:
        """Refuse ``other`` (a loop's timing) unless this one (a plant's) has the same step and
        at least as many steps.

        Raises:
            ConfigError: naming both periods (:meth:`require_period`) or both durations.
        """
        other.require_period(self, what)
        if other.n_steps > self.n_steps:
            raise ConfigError(
                f"{what} was built for {self.duration_s!r} s ({self.n_steps} steps) but is run "
                f"for {other.duration_s!r} s ({other.n_steps} steps)"
            )


def require_timing(timing: object, what: str) -> Timing:
    """``timing`` after checking it is a :class:`Timing`: a part that needs a period takes
    the run's Timing, never a bare float.

    Raises:
        ConfigError: naming ``what`` and the value.
    """
    if not isinstance(timing, Timing):
        raise ConfigError(
            f"{what}: timing = {timing!r} is not a Timing; give the run's Timing "
            "(scenario.timing or spec.timing)"
        )
    return timing
