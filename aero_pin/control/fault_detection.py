"""The rotors' effectiveness as the flight controller knows it: the true one, a delay late.

A flight controller with ESC telemetry (each motor's speed and current) learns that a rotor
lost thrust some time after it happened: the telemetry's period and the detector's
confirmation window. The cascade's fault-aware allocation (docs/allocation.md) is given the
true effectiveness that late,

    rho_known(t_k) = rho(t_k - delay)  for t_k >= delay,   1 before (a healthy start),

with the delay ``fault_detection_delay_s`` a whole number ``d`` of control periods, so that
``rho_known`` at sample ``k`` is the plant's own ``rho`` at sample ``k - d``, the same
number (the controller sees the schedule only at its samples; a fraction of a period would
ask for it between them). The delay is a choice of the run (the run spec's
``fault_detection_delay_s``, beside ``allocation``), not of the scenario: the scenario says
what happens to the vehicle, the run says what its controller knows of it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from aero_pin.disturbances.additive import FaultTarget
from aero_pin.disturbances.targets import effectiveness_for
from aero_pin.exceptions import ConfigError
from aero_pin.timing import Timing

DEFAULT_FAULT_DETECTION_DELAY_S = 0.1
"""The default detection delay [s]: a few telemetry periods of a common ESC protocol and a
detector's confirmation, rounded up (the value the toolkit's studies assume)."""

CHUNK_STEPS = 500
"""Samples tabulated per call (the plants' stage tables' chunk, so that the compiled loop and
the Python loop evaluate the schedule over the same blocks of time)."""


def detection_delay_steps(delay_s: object, timing: Timing) -> int:
    """The detection delay in control periods ``d``.

    Raises:
        ConfigError: ``delay_s`` is not a finite number >= 0 or not a whole number of the
            run's control periods.
    """
    if isinstance(delay_s, bool) or not isinstance(delay_s, int | float):
        raise ConfigError(f"fault_detection_delay_s = {delay_s!r}; need a number >= 0 [s]")
    delay = float(delay_s)
    if not (math.isfinite(delay) and delay >= 0.0):
        raise ConfigError(f"fault_detection_delay_s = {delay_s!r}; need a finite value >= 0 [s]")
    dt = timing.dt_s
    steps = round(delay / dt)
    if abs(steps * dt - delay) > 1e-9 * max(dt, delay):
        raise ConfigError(
            f"fault_detection_delay_s = {delay_s!r} is not a whole number of control periods "
            f"({dt:g} s)"
        )
    return int(steps)


class KnownEffectiveness:
    """``rho_known`` (module docstring) of ``n_rotors`` rotors, a chunk of samples at a time.

    Args:
        effectiveness: the true schedule, vectorised: ``t`` (T,) [s] -> (T, n) [0..1]; None
            for healthy rotors throughout.
        n_rotors: n.
        delay_s: the detection delay [s] (:func:`detection_delay_steps`).
        timing: the plant's timing (its last sample is the last one asked for).
        chunk_steps: samples per block of :meth:`at`.
    """

    def __init__(
        self,
        effectiveness: Callable[[np.ndarray], np.ndarray] | None,
        n_rotors: int,
        delay_s: float,
        timing: Timing,
        chunk_steps: int = CHUNK_STEPS,
    ) -> None:
        self.delay_s = float(delay_s)
        self.delay_steps = detection_delay_steps(delay_s, timing)
        self.n_rotors = int(n_rotors)
        self._fn = effectiveness
        self._dt = timing.dt_s
        self._last = timing.n_steps
        self._size = int(chunk_steps)
        self._first = -1
        self._values = np.ones((0, self.n_rotors))

    @classmethod
    def of(cls, plant, delay_s: float) -> KnownEffectiveness:
        """What a rotorcraft ``plant``'s controller knows of its rotors' effectiveness: the
        plant's fault schedule read per rotor, as the plant applies it (stage 0 of each
        period), late by ``delay_s``."""
        rho = effectiveness_for(
            plant.fault, FaultTarget.ROTORS, plant.n_rotors, plant.timing, plant.name
        )
        chunk = plant.stage_tables()["arm"].chunk_steps
        return cls(rho, plant.n_rotors, delay_s, plant.timing, chunk)

    def block(self, k_first: int, count: int) -> np.ndarray:
        """``rho_known`` of samples ``k_first .. k_first + count - 1``: (count, n), C order.

        The schedule is evaluated at ``(k - d) dt``, the times the plant's own table
        evaluates sample ``k - d`` at, so the two give one number."""
        out = np.ones((count, self.n_rotors))
        steps = k_first + np.arange(count) - self.delay_steps
        late = steps >= 0
        if self._fn is not None and late.any():
            t = steps[late] * self._dt
            out[late] = np.asarray(self._fn(t), dtype=float).reshape(t.size, self.n_rotors)
        return out

    def at(self, k: int) -> np.ndarray:
        """``rho_known`` at sample ``k`` (n,), from the block of :data:`CHUNK_STEPS` samples
        that holds it (the block the compiled loop reads)."""
        i = k - self._first
        if not 0 <= i < self._values.shape[0]:
            self._first = (k // self._size) * self._size
            self._values = self.block(
                self._first, max(1, min(self._size, self._last - self._first + 1))
            )
            i = k - self._first
        return self._values[i]
