"""Sensing of the ``vehicle`` plant: the controller and the observer see a measured state.

The measured channels (the six positions and the six rates the loop's parts read) are the
true ones ``delay_s`` earlier, sampled at ``sample_rate_hz`` and held between samples, plus
white Gaussian noise per channel group and, on the three angle rates, a gyro bias that walks
(its increments over a sample interval ``T`` have variance ``gyro_bias_walk^2 T``). All of
it is seeded: member b of a batch draws from ``(seed of member b, stream, chunk)``, so a run
is the same however it is split.

The bias is added to the Euler-angle rates the loop measures; near level flight these are the
body rates (the map differs from the identity by O(tilt)).

Timing: ``delay_s`` must be a whole number of control periods and ``sample_rate_hz`` must
divide the control rate (a sensor sample falls on a control sample). Before t = 0 the sensor
shows the initial state. The perfect sensor (no ``[sensing]`` table) is the default.

What the loop logs as ``x`` and ``v`` stays the truth; the measured channels are logged as
``measured_channels`` (12 per sample: positions, then rates).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from aero_pin.exceptions import ConfigError
from aero_pin.timing import Timing
from aero_pin.vehicle import tables

NOISE_GROUPS = ("position_noise_m", "attitude_noise_rad", "velocity_noise_m_s", "rate_noise_rad_s")
"""The white-noise standard deviations, one per group of three channels, in channel order."""

SENSOR_STREAM = 7_141
"""The random stream of the sensor noise (beside a member's seed), so it never repeats the
additive noise's numbers."""


@dataclass(frozen=True)
class Sensing:
    """The measured state (module docstring).

    Attributes:
        delay_s: transport delay [s], >= 0, a whole number of control periods.
        sample_rate_hz: the sensor's rate [Hz], dividing the control rate; None: the
            control rate.
        position_noise_m, attitude_noise_rad, velocity_noise_m_s, rate_noise_rad_s: white
            noise standard deviations per channel [m, rad, m/s, rad/s], >= 0.
        gyro_bias_walk_rad_s_sqrt_s: the angle-rate bias's random-walk density
            [rad/s/sqrt(s)], >= 0.
    """

    delay_s: float = 0.0
    sample_rate_hz: float | None = None
    position_noise_m: float = 0.0
    attitude_noise_rad: float = 0.0
    velocity_noise_m_s: float = 0.0
    rate_noise_rad_s: float = 0.0
    gyro_bias_walk_rad_s_sqrt_s: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "sample_rate_hz" and value is None:
                continue
            tables.require_number("sensing", f.name, value, positive=f.name == "sample_rate_hz")

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> Sensing:
        """From a scenario's ``[sensing]`` table (keys: the attribute names)."""
        return tables.from_table(cls, "sensing", table)

    def to_table(self) -> dict[str, float]:
        """The ``[sensing]`` table that gives this (unset options left out)."""
        return tables.to_table(self)

    def steps(self, timing: Timing) -> tuple[int, int]:
        """``(delay, every)``: the delay and the sensor's interval in control periods.

        Raises:
            ConfigError: the delay is not a whole number of periods or not shorter than the
                run, or the sensor's rate does not divide the control rate.
        """
        dt = timing.dt_s
        delay = round(self.delay_s / dt)
        if abs(delay * dt - self.delay_s) > 1e-9 * max(dt, self.delay_s):
            raise ConfigError(
                f"[sensing] delay_s = {self.delay_s!r} is not a whole number of control periods "
                f"({dt:g} s)"
            )
        if self.delay_s >= timing.duration_s:
            raise ConfigError(
                f"[sensing] delay_s = {self.delay_s!r} is not shorter than the run "
                f"({timing.duration_s:g} s)"
            )
        every = 1
        if self.sample_rate_hz is not None:
            ratio = 1.0 / (dt * self.sample_rate_hz)
            every = round(ratio)
            if every < 1 or abs(every - ratio) > 1e-9 * ratio:
                raise ConfigError(
                    f"[sensing] sample_rate_hz = {self.sample_rate_hz!r} does not divide the "
                    f"control rate ({1.0 / dt:g} Hz)"
                )
        return delay, every

    @property
    def noisy(self) -> bool:
        """Some noise or bias is on."""
        return any(getattr(self, g) > 0 for g in NOISE_GROUPS) or (
            self.gyro_bias_walk_rad_s_sqrt_s > 0
        )


class SensorNoise:
    """The measurement noise and bias of every sample, per member, a chunk at a time: rows
    (C, M, 12) [m, rad, m/s, rad/s], the sum of the white noise and the angle-rate bias at
    each sample (M = the members, or 1 when there is no noise)."""

    def __init__(
        self, sensing: Sensing, seeds: Sequence[int], dt_s: float, chunk_steps: int = 500
    ) -> None:
        self.sensing = sensing
        self.seeds = [int(s) for s in seeds]
        self.dt_s = dt_s
        self.chunk_steps = chunk_steps
        self._sigma = np.repeat([getattr(sensing, g) for g in NOISE_GROUPS], 3)
        self._walk = sensing.gyro_bias_walk_rad_s_sqrt_s * math.sqrt(dt_s)
        self._bias_at: dict[int, np.ndarray] = {0: np.zeros((len(self.seeds), 3))}

    def _draws(self, chunk: int) -> tuple[np.ndarray, np.ndarray]:
        """White noise (C, M, 12) and bias increments (C, M, 3) of chunk ``chunk``."""
        c = self.chunk_steps
        white, walk = np.empty((c, len(self.seeds), 12)), np.empty((c, len(self.seeds), 3))
        for m, seed in enumerate(self.seeds):
            rng = np.random.default_rng([seed, SENSOR_STREAM, chunk])
            white[:, m] = rng.standard_normal((c, 12)) * self._sigma
            walk[:, m] = rng.standard_normal((c, 3)) * self._walk
        return white, walk

    def _bias_start(self, chunk: int) -> np.ndarray:
        """The bias at the first sample of chunk ``chunk`` (M, 3), walked from 0."""
        known = max(c for c in self._bias_at if c <= chunk)
        bias = self._bias_at[known]
        for c in range(known, chunk):
            bias = bias + self._draws(c)[1].sum(axis=0)
            self._bias_at[c + 1] = bias
        return bias

    def chunk(self, k_first: int) -> np.ndarray:
        """The rows of samples ``k_first .. k_first + chunk_steps - 1`` (``k_first`` a
        multiple of ``chunk_steps``, or any sample: its chunk's rows from there)."""
        index, offset = divmod(k_first, self.chunk_steps)
        white, walk = self._draws(index)
        bias = self._bias_start(index) + np.cumsum(walk, axis=0) - walk  # at each sample
        white[:, :, 9:12] += bias
        return white[offset:]

    def stages(self, k: int) -> np.ndarray:
        """The row of sample ``k`` alone, (1, M, 12)."""
        return self.chunk(k)[:1]
