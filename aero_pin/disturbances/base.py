"""Additive disturbances: accelerations added to the six channels, and their null object.

A disturbance ``d(t)`` is added to the channel accelerations of the plant,
``xdd = f + g * rho * u + d``, in [m/s^2] for x, y, z and [rad/s^2] for phi, theta, psi.

Shapes: ``d(t)`` for a scalar time [s] is ``(n_batch, 6)``; for an array of times of shape
``T`` it is ``T + (n_batch, 6)``. Deterministic disturbances have ``n_batch = 1`` and
broadcast against a batch of any size; random ones have one row per seed.

Returned arrays may be shared, read-only buffers (a call is then an index lookup, not an
allocation): add them, never write into them.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from aero_pin.exceptions import ConfigError, DimensionError
from aero_pin.params import CHANNELS
from aero_pin.timefunction import TimeFunction

N_CHANNELS = len(CHANNELS)


def readonly(array: np.ndarray) -> np.ndarray:
    """``array`` as float64, marked read-only (so a shared buffer cannot be corrupted)."""
    out = np.array(array, dtype=float)
    out.setflags(write=False)
    return out


ZEROS_ROW = readonly(np.zeros((1, N_CHANNELS)))
"""A read-only ``(1, 6)`` zero row, returned by every null disturbance."""

ONES = readonly(np.ones(N_CHANNELS))
"""A read-only ``(6,)`` row of ones, the healthy effectiveness."""


MIN_ROTORS = 4
"""The fewest rotors a multirotor with independent thrust, roll, pitch and yaw has."""


def entry_count(owner: str, **values: object) -> int:
    """The number of entries of a schedule whose fields are ``values``: the length of the
    fields given as sequences (they must agree), or six (the channels) when all are scalars.

    A schedule's entries are the six channels, or one per rotor when the fault acts on
    rotors (:class:`aero_pin.disturbances.FaultTarget`), so any count >= 1 is accepted here;
    the plant that applies it checks the count against its inputs.

    Raises:
        ConfigError: two fields give different counts, or fewer than :data:`MIN_ROTORS`.
    """
    counts = {
        name: len(value)
        for name, value in values.items()
        if isinstance(value, Sequence | np.ndarray) and not isinstance(value, str)
    }
    if len(set(counts.values())) > 1:
        given = ", ".join(f"{name} has {count}" for name, count in counts.items())
        raise ConfigError(
            f"{owner}: {given} entries; give one number or the same count for each (six "
            f"channels {', '.join(CHANNELS)}, or one per rotor)"
        )
    few = {name: count for name, count in counts.items() if count < MIN_ROTORS}
    if few:
        name, count = next(iter(few.items()))
        raise ConfigError(
            f"{owner}.{name} = {values[name]!r} ({count} entries) is not allowed: give one "
            f"number or {N_CHANNELS} (channels {', '.join(CHANNELS)}), or one per rotor "
            f"({MIN_ROTORS} or more)"
        )
    return next(iter(counts.values()), N_CHANNELS)


def channel_vector(
    value: float | Sequence[float] | np.ndarray,
    name: str,
    *,
    low: float = -math.inf,
    high: float = math.inf,
    allow_inf: bool = False,
    width: int = N_CHANNELS,
) -> tuple[float, ...]:
    """A scalar or ``width`` per-entry values as a tuple of ``width`` floats, range-checked.

    Args:
        value: one number (used on every entry) or ``width`` of them: six in channel order
            x, y, z, phi, theta, psi, or one per rotor (:func:`entry_count`).
        name: what the value is, for the error message (``"StepEffectiveness.rho_after"``).
        low, high: inclusive bounds every entry must respect.
        allow_inf: accept +-inf entries (for example "never" as an onset time).
        width: the number of entries (six channels by default).

    Raises:
        ConfigError: wrong length, not a number, or out of [low, high].
    """
    arr = np.asarray(value, dtype=object)
    if arr.ndim == 0:
        arr = np.full(width, arr.item(), dtype=object)
    if arr.shape != (width,):
        what = f"channels {', '.join(CHANNELS)}" if width == N_CHANNELS else "one per entry"
        raise ConfigError(f"{name} = {value!r} is not allowed: give one number or {width} ({what})")
    out = []
    for entry in arr:
        if isinstance(entry, bool) or not isinstance(entry, int | float | np.integer | np.floating):
            raise ConfigError(f"{name} = {value!r} is not allowed: entries must be numbers")
        entry = float(entry)
        if math.isnan(entry) or (math.isinf(entry) and not allow_inf):
            raise ConfigError(f"{name} = {value!r} is not allowed: entries must be finite")
        if not low <= entry <= high:
            raise ConfigError(
                f"{name} = {value!r} is not allowed: entries must lie in [{low}, {high}]"
            )
        out.append(entry)
    return tuple(out)


class Disturbance(TimeFunction):
    """An additive channel acceleration ``d(t)`` [m/s^2, rad/s^2], shape ``(n_batch, 6)``.

    Subclasses implement :meth:`at_times` (vectorised over time) and may override
    :meth:`at_time` with a faster scalar path; the plant's hot path may call
    :meth:`at_time` directly to skip the type dispatch of ``__call__``.
    """

    @property
    def n_batch(self) -> int:
        """Rows of the returned array: 1 (broadcasts to any batch) or the number of seeds."""
        return 1

    @abstractmethod
    def at_times(self, t_s: np.ndarray) -> np.ndarray:
        """``d(t)`` at an array of times [s], shape ``t.shape + (n_batch, 6)``; one time
        gives ``(n_batch, 6)`` (:meth:`at_time`, or calling the object)."""

    def __add__(self, other: Disturbance) -> SumOfDisturbances:
        if not isinstance(other, Disturbance):
            return NotImplemented
        return SumOfDisturbances((self, other))


@dataclass(frozen=True)
class NoDisturbance(Disturbance):
    """The null disturbance: ``d(t) = 0``, shape ``(1, 6)``."""

    def at_time(self, t_s: float) -> np.ndarray:
        return ZEROS_ROW

    def at_times(self, t_s: np.ndarray) -> np.ndarray:
        return np.zeros(np.shape(t_s) + (1, N_CHANNELS))


@dataclass(frozen=True)
class SumOfDisturbances(Disturbance):
    """``d(t) = sum_j d_j(t)``; rows broadcast (each term has 1 row or the common n_batch).

    Attributes:
        terms: the disturbances to add. :class:`NoDisturbance` terms are dropped.
    """

    terms: tuple[Disturbance, ...] = ()

    def __post_init__(self) -> None:
        terms = tuple(_flatten(self.terms))
        for term in terms:
            if not isinstance(term, Disturbance):
                raise ConfigError(
                    f"SumOfDisturbances: {term!r} is not a Disturbance (d(t) -> (n_batch, 6))"
                )
        # Deterministic (1, 6) terms first, so that a batch-sized array is added only once.
        terms = tuple(
            sorted(
                (term for term in terms if not isinstance(term, NoDisturbance)),
                key=lambda term: term.n_batch > 1,
            )
        )
        sizes = {term.n_batch for term in terms} - {1}
        if len(sizes) > 1:
            raise DimensionError(
                f"SumOfDisturbances: terms have batch sizes {sorted(sizes)}; each must be 1 or "
                "the same N"
            )
        object.__setattr__(self, "terms", terms)

    @property
    def n_batch(self) -> int:
        return max((term.n_batch for term in self.terms), default=1)

    def at_time(self, t_s: float) -> np.ndarray:
        if not self.terms:
            return ZEROS_ROW
        total = self.terms[0].at_time(t_s)
        for term in self.terms[1:]:
            total = total + term.at_time(t_s)
        return total

    def at_times(self, t_s: np.ndarray) -> np.ndarray:
        if not self.terms:
            return np.zeros(np.shape(t_s) + (1, N_CHANNELS))
        total = self.terms[0].at_times(t_s)
        for term in self.terms[1:]:
            total = total + term.at_times(t_s)
        return total


def _flatten(terms: Iterable[Disturbance]) -> Iterable[Disturbance]:
    for term in terms:
        if isinstance(term, SumOfDisturbances):
            yield from term.terms
        else:
            yield term
