"""Bounded uniform noise |d_i| <= D_i (paper Assumption 1, Section 5.1: D_i = 0.018).

Each batch member b draws its own samples from ``np.random.default_rng(seeds[b])``, so a
batch equals the single runs with the same seeds. The noise is sampled at its own fixed rate
(``rate_hz``, 100 Hz by default) and held between samples (zero-order hold), independently
of the control rate and of the integration step (docs/design.md 4.3): changing the RK4 step
does not change the disturbance. Sample k holds on ``[k / rate_hz, (k + 1) / rate_hz)``.

The table of samples for the run is drawn at construction, so a call is an index lookup.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from aero_pin.disturbances.base import N_CHANNELS, Disturbance, channel_vector, readonly
from aero_pin.exceptions import ConfigError

DEFAULT_NOISE_RATE_HZ = 100.0
"""Default noise sample rate [Hz]. The paper does not give one (docs/design.md 3.13). 100 Hz is
below the 1 kHz control rate, so the plant sees a held, band-limited signal rather than a
new value at every sample, and it divides the control rate, so the noise only changes at
control-sample instants."""

BOUNDARY_SNAP = 1e-11
"""Times within this fraction of a noise period below a sample boundary count as on it.

It absorbs the rounding of ``t = k dt`` (under 4e-12 periods for runs up to 200 s), so
equal times computed in different ways (``30 * 1e-3`` and ``120 * 2.5e-4``) fall in the
same sample, while a left limit such as the plant's RK4 end stage ``t_{k+1} - 1e-9 dt``
(1e-10 periods at 100 Hz and 1 kHz) stays in the old sample. Compute times as ``k * dt``:
a time accumulated by ``t += dt`` drifts by more than this."""


def as_seeds(seeds: int | Sequence[int]) -> tuple[int, ...]:
    """One seed or a sequence of seeds as a non-empty tuple of ints >= 0."""
    values = (seeds,) if isinstance(seeds, int | np.integer) else tuple(seeds)
    if not values:
        raise ConfigError("seeds = () is not allowed: give at least one seed")
    for seed in values:
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ConfigError(f"seed {seed!r} is not allowed: seeds must be integers >= 0")
    return tuple(int(s) for s in values)


@dataclass(frozen=True)
class BoundedUniformNoise(Disturbance):
    """Uniform noise on [-D_i, D_i) per channel, held at ``rate_hz``; shape ``(N, 6)``.

    ``d_{b,i}(t) = D_i (2 u_{b,k,i} - 1)``, ``k = floor(t rate_hz)``, with u uniform on
    [0, 1) from the generator of seed b. Mean 0, variance D_i^2 / 3.

    Attributes:
        bound: D_i [m/s^2 on x, y, z; rad/s^2 on phi, theta, psi], one value or six, >= 0.
        rate_hz: sample rate of the noise [Hz], > 0.
        seeds: one seed per batch member (an int is a batch of one).
        duration_s: the run length the table covers [s]; queries must lie in
            [0, duration_s] (up to the boundary snap).

    The table holds ``8 * 6 * N * (duration_s * rate_hz + 1)`` bytes: 96 MB for N = 1000
    over 20 s at 100 Hz.
    """

    bound: float | tuple[float, ...] = 0.018
    rate_hz: float = DEFAULT_NOISE_RATE_HZ
    seeds: int | Sequence[int] = 0
    duration_s: float = 20.0
    _table: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        bound = channel_vector(self.bound, "BoundedUniformNoise.bound", low=0.0)
        for name in ("rate_hz", "duration_s"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ConfigError(
                    f"BoundedUniformNoise.{name} = {value!r} is not allowed: it must be > 0"
                )
        seeds = as_seeds(self.seeds)
        n_samples = math.floor(self.duration_s * self.rate_hz + BOUNDARY_SNAP) + 1
        table = np.empty((n_samples, len(seeds), N_CHANNELS))
        for b, seed in enumerate(seeds):  # construction only: one generator per member
            table[:, b, :] = np.random.default_rng(seed).random((n_samples, N_CHANNELS))
        table *= 2.0 * np.asarray(bound)
        table -= np.asarray(bound)
        object.__setattr__(self, "bound", bound)
        object.__setattr__(self, "seeds", seeds)
        object.__setattr__(self, "rate_hz", float(self.rate_hz))
        object.__setattr__(self, "duration_s", float(self.duration_s))
        object.__setattr__(self, "_table", readonly(table))

    @property
    def n_batch(self) -> int:
        return self._table.shape[1]  # one member per seed

    @property
    def samples(self) -> np.ndarray:
        """The whole held table, shape ``(n_samples, N, 6)``; row k holds from k / rate_hz."""
        return self._table

    def at_time(self, t_s: float) -> np.ndarray:
        k = int(t_s * self.rate_hz + BOUNDARY_SNAP)
        if t_s < 0.0 or k >= len(self._table):
            self._out_of_range(t_s)
        return self._table[k]

    def at_times(self, t_s: np.ndarray) -> np.ndarray:
        t = np.asarray(t_s, dtype=float)
        k = np.floor(t * self.rate_hz + BOUNDARY_SNAP).astype(np.int64)
        if t.size and (t.min() < 0.0 or k.max() >= len(self._table)):
            self._out_of_range(float(t.min() if t.min() < 0.0 else t.max()))
        return self._table[k]

    def _out_of_range(self, t_s: float) -> None:
        raise ConfigError(
            f"BoundedUniformNoise queried at t = {t_s!r} s: the noise was drawn for "
            f"[0, {self.duration_s}] s; build it with a longer duration_s"
        )
