"""Actuator effectiveness schedules rho(t) in [0, 1] per channel (1 = healthy).

docs/design.md 3.1: the paper's mu of eqs (38)-(39) is read as the effectiveness
rho that multiplies the input, ``xdd = f + g * rho(t) * u + ...``; rho = 1 is a healthy
channel, rho = 0 a dead one. How a schedule enters the plant (multiplying the input, or its
value added as an acceleration signal) is chosen by :class:`aero_pin.disturbances.FaultModel`.

Shapes: ``rho(t)`` for a scalar time [s] is ``(n,)`` (the same for every batch member, so it
broadcasts against ``(N, n)``); for an array of times of shape ``T`` it is ``T + (n,)``. The
``n`` entries (:attr:`EffectivenessSchedule.entries`) are the six channels, or one per rotor
for a fault that acts on rotors; a schedule given only scalars has six (and, being the same
on every entry, converts to any rotor count, :mod:`aero_pin.disturbances.targets`).
Returned arrays may be shared read-only buffers.

Schedules compose by product: ``StepEffectiveness(8.0, 0.9) * PaperFaultSchedule()``.
"""

from __future__ import annotations

import bisect
import math
from abc import abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from aero_pin.disturbances.base import N_CHANNELS, ONES, channel_vector, entry_count, readonly
from aero_pin.exceptions import ConfigError
from aero_pin.timefunction import TimeFunction

_UNIT = {"low": 0.0, "high": 1.0}


class EffectivenessSchedule(TimeFunction):
    """rho(t) in [0, 1] per entry; ``__call__(t_s) -> (n,)`` or ``t.shape + (n,)``.

    Subclasses implement :meth:`at_times` and :attr:`faulted_channels`, and may override
    :meth:`at_time` with a faster scalar path (the plant's hot path may call it directly).
    """

    @abstractmethod
    def at_times(self, t_s: np.ndarray) -> np.ndarray:
        """rho at an array of times [s], shape ``t.shape + (n,)``, entries in [0, 1]; one
        time gives ``(n,)`` (:meth:`at_time`, or calling the object)."""

    @property
    @abstractmethod
    def faulted_channels(self) -> tuple[bool, ...]:
        """For each entry, whether rho can differ from 1 at some time."""

    @property
    def entries(self) -> int:
        """The number of entries of rho(t): six channels, or one per rotor."""
        return len(self.faulted_channels)

    def change_times(self) -> tuple[tuple[float, ...], ...]:
        """Per channel, the times [s] at which rho jumps (an onset or a step); none by default.

        Metrics use them to time an observer's response to each abrupt change.
        """
        return ((),) * self.entries

    def scaled_row(self, scale: np.ndarray | tuple[float, ...]) -> Callable[[float], np.ndarray]:
        """A scalar-time function ``t -> scale * rho(t)``, shape ``(1, n)``, for hot paths.

        The default costs one multiply more than :meth:`at_time`; schedules with
        precomputed coefficients fold ``scale`` into them.
        """
        row = readonly(np.reshape(scale, (1, self.entries)))
        at_time = self.at_time
        return lambda t_s: row * at_time(t_s)

    def __mul__(self, other: EffectivenessSchedule) -> ProductEffectiveness:
        if not isinstance(other, EffectivenessSchedule):
            return NotImplemented
        return ProductEffectiveness((self, other))


@dataclass(frozen=True)
class NoFault(EffectivenessSchedule):
    """The null schedule: rho(t) = 1 on every channel."""

    def at_time(self, t_s: float) -> np.ndarray:
        return ONES

    def at_times(self, t_s: np.ndarray) -> np.ndarray:
        return np.ones(np.shape(t_s) + (N_CHANNELS,))

    @property
    def faulted_channels(self) -> tuple[bool, ...]:
        return (False,) * N_CHANNELS


@dataclass(frozen=True)
class ConstantEffectiveness(EffectivenessSchedule):
    """rho(t) = rho for all t.

    Attributes:
        rho: one value, six (channel order) or one per rotor, each in [0, 1].
    """

    rho: float | tuple[float, ...] = 1.0
    _rho: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        width = entry_count("ConstantEffectiveness", rho=self.rho)
        rho = channel_vector(self.rho, "ConstantEffectiveness.rho", **_UNIT, width=width)
        object.__setattr__(self, "rho", rho)
        object.__setattr__(self, "_rho", readonly(rho))

    def at_time(self, t_s: float) -> np.ndarray:
        return self._rho

    def at_times(self, t_s: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self._rho, np.shape(t_s) + self._rho.shape).copy()

    @property
    def faulted_channels(self) -> tuple[bool, ...]:
        return tuple(r != 1.0 for r in self.rho)


@dataclass(frozen=True)
class StepEffectiveness(EffectivenessSchedule):
    """A step: rho = rho_before for t < t_step_s, rho = rho_after for t >= t_step_s.

    The paper's "10 % failure at 8 s" (Section 5.2) is ``StepEffectiveness(8.0, 0.9)``: the
    paper does not say which actuator fails, so the toolkit applies the loss to all six
    channels (a scalar ``rho_after``).

    Attributes:
        t_step_s: step time [s].
        rho_after: effectiveness from t_step_s on, one value, six (channels) or one per
            rotor, in [0, 1].
        rho_before: effectiveness before t_step_s, as ``rho_after``.
    """

    t_step_s: float
    rho_after: float | tuple[float, ...]
    rho_before: float | tuple[float, ...] = 1.0
    _before: np.ndarray = field(init=False, repr=False, compare=False)
    _after: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.t_step_s, int | float) and math.isfinite(self.t_step_s)):
            raise ConfigError(
                f"StepEffectiveness.t_step_s = {self.t_step_s!r} is not allowed: it must be a "
                "finite time [s]"
            )
        width = entry_count(
            "StepEffectiveness", rho_after=self.rho_after, rho_before=self.rho_before
        )
        after = channel_vector(self.rho_after, "StepEffectiveness.rho_after", **_UNIT, width=width)
        before = channel_vector(
            self.rho_before, "StepEffectiveness.rho_before", **_UNIT, width=width
        )
        object.__setattr__(self, "t_step_s", float(self.t_step_s))
        object.__setattr__(self, "rho_after", after)
        object.__setattr__(self, "rho_before", before)
        object.__setattr__(self, "_after", readonly(after))
        object.__setattr__(self, "_before", readonly(before))

    def at_time(self, t_s: float) -> np.ndarray:
        return self._after if t_s >= self.t_step_s else self._before

    def at_times(self, t_s: np.ndarray) -> np.ndarray:
        after = (np.asarray(t_s) >= self.t_step_s)[..., None]
        return np.where(after, self._after, self._before)

    @property
    def faulted_channels(self) -> tuple[bool, ...]:
        return tuple(
            a != 1.0 or b != 1.0 for a, b in zip(self.rho_after, self.rho_before, strict=True)
        )

    def change_times(self) -> tuple[tuple[float, ...], ...]:
        return tuple(
            (self.t_step_s,) if a != b else ()
            for a, b in zip(self.rho_after, self.rho_before, strict=True)
        )


@dataclass(frozen=True)
class SinusoidalEffectiveness(EffectivenessSchedule):
    """Per entry: rho_i = 1 before onset_i, then a biased sinusoid of a common frequency.

    ``rho_i(t) = offset_i + sin_amplitude_i sin(omega t) + cos_amplitude_i cos(omega t)``
    for ``t >= onset_s_i``, and 1 for ``t < onset_s_i`` (``onset_s_i = inf``: healthy). The
    formula continues after the paper's 20 s horizon.

    Attributes:
        omega_rad_s: angular frequency omega [rad/s], shared by the channels.
        onset_s: fault onset per entry [s] (inf = never); one value or one per entry (six
            channels, or one per rotor), as the fields below.
        offset, sin_amplitude, cos_amplitude: per entry, with
            ``offset -+ (|sin_amplitude| + |cos_amplitude|)`` inside [0, 1], so rho stays in
            [0, 1] at all times.
    """

    omega_rad_s: float = 0.0
    onset_s: float | tuple[float, ...] = math.inf
    offset: float | tuple[float, ...] = 1.0
    sin_amplitude: float | tuple[float, ...] = 0.0
    cos_amplitude: float | tuple[float, ...] = 0.0
    _onsets: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _coefficients: tuple[np.ndarray, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        owner = type(self).__name__
        if not (isinstance(self.omega_rad_s, int | float) and math.isfinite(self.omega_rad_s)):
            raise ConfigError(
                f"{owner}.omega_rad_s = {self.omega_rad_s!r} is not allowed: it must be finite"
            )
        n = entry_count(
            owner,
            onset_s=self.onset_s,
            offset=self.offset,
            sin_amplitude=self.sin_amplitude,
            cos_amplitude=self.cos_amplitude,
        )
        onset = channel_vector(self.onset_s, f"{owner}.onset_s", allow_inf=True, width=n)
        offset = channel_vector(self.offset, f"{owner}.offset", **_UNIT, width=n)
        a_sin = channel_vector(self.sin_amplitude, f"{owner}.sin_amplitude", width=n)
        a_cos = channel_vector(self.cos_amplitude, f"{owner}.cos_amplitude", width=n)
        swing = np.abs(a_sin) + np.abs(a_cos)
        if np.any(np.asarray(offset) - swing < 0.0) or np.any(np.asarray(offset) + swing > 1.0):
            raise ConfigError(
                f"{owner}: offset {offset} -+ (|sin_amplitude| + |cos_amplitude|) {tuple(swing)} "
                "leaves [0, 1]; rho must stay in [0, 1]"
            )
        object.__setattr__(self, "onset_s", onset)
        object.__setattr__(self, "offset", offset)
        object.__setattr__(self, "sin_amplitude", a_sin)
        object.__setattr__(self, "cos_amplitude", a_cos)
        object.__setattr__(self, "omega_rad_s", float(self.omega_rad_s))
        # Scalar fast path: between consecutive onsets the active set is fixed, so
        # rho = [1, sin, cos] @ C_j with C_j (3, n) precomputed per interval j.
        onsets = tuple(sorted({o for o in onset if math.isfinite(o)}))
        coefficients = [np.stack([np.ones(n), np.zeros(n), np.zeros(n)])]
        for boundary in onsets:
            active = np.asarray(onset) <= boundary
            coefficients.append(
                np.stack(
                    [
                        np.where(active, offset, 1.0),
                        np.where(active, a_sin, 0.0),
                        np.where(active, a_cos, 0.0),
                    ]
                )
            )
        object.__setattr__(self, "_onsets", onsets)
        object.__setattr__(self, "_coefficients", tuple(readonly(c) for c in coefficients))

    def at_time(self, t_s: float) -> np.ndarray:
        j = bisect.bisect_right(self._onsets, t_s)
        if j == 0:
            return self._coefficients[0][0]
        wt = self.omega_rad_s * t_s
        return np.dot((1.0, math.sin(wt), math.cos(wt)), self._coefficients[j])

    def scaled_row(self, scale: np.ndarray | tuple[float, ...]) -> Callable[[float], np.ndarray]:
        row = readonly(np.reshape(scale, (1, self.entries)))
        coefficients = tuple(readonly(c * row) for c in self._coefficients)
        onsets, omega = self._onsets, self.omega_rad_s

        def scaled_at_time(t_s: float) -> np.ndarray:
            j = bisect.bisect_right(onsets, t_s)
            if j == 0:
                return row
            wt = omega * t_s
            return np.dot((1.0, math.sin(wt), math.cos(wt)), coefficients[j])[None, :]

        return scaled_at_time

    def at_times(self, t_s: np.ndarray) -> np.ndarray:
        t = np.asarray(t_s, dtype=float)[..., None]
        wt = self.omega_rad_s * t
        value = (
            np.asarray(self.offset)
            + np.asarray(self.sin_amplitude) * np.sin(wt)
            + np.asarray(self.cos_amplitude) * np.cos(wt)
        )
        return np.where(t >= np.asarray(self.onset_s), value, 1.0)

    @property
    def faulted_channels(self) -> tuple[bool, ...]:
        return tuple(
            math.isfinite(o) and (c != 1.0 or s != 0.0 or k != 0.0)
            for o, c, s, k in zip(
                self.onset_s, self.offset, self.sin_amplitude, self.cos_amplitude, strict=True
            )
        )

    def change_times(self) -> tuple[tuple[float, ...], ...]:
        return tuple(
            (onset,) if faulted else ()
            for onset, faulted in zip(self.onset_s, self.faulted_channels, strict=True)
        )


@dataclass(frozen=True)
class PaperFaultSchedule(SinusoidalEffectiveness):
    """The paper's time-varying faults, eqs (38)-(39), read as effectiveness (docs/design.md 3.1).

    Channel x ("control channel 1"): rho = 1 on [0, 6), 0.5 + 0.1 sin(0.3 pi t) from 6 s.
    Channel theta (pitch, "control channel 4", docs/design.md 3.4): rho = 1 on [0, 4),
    0.6 + 0.1 cos(0.3 pi t) from 4 s. The other channels stay healthy (rho = 1).
    """

    omega_rad_s: float = 0.3 * math.pi
    onset_s: tuple[float, ...] = (6.0, math.inf, math.inf, math.inf, 4.0, math.inf)
    offset: tuple[float, ...] = (0.5, 1.0, 1.0, 1.0, 0.6, 1.0)
    sin_amplitude: tuple[float, ...] = (0.1, 0.0, 0.0, 0.0, 0.0, 0.0)
    cos_amplitude: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.1, 0.0)


@dataclass(frozen=True)
class ProductEffectiveness(EffectivenessSchedule):
    """rho(t) = prod_j rho_j(t) (independent losses compound); faulted where any factor is.

    Attributes:
        factors: the schedules to multiply (nested products are flattened).
    """

    factors: tuple[EffectivenessSchedule, ...] = ()

    def __post_init__(self) -> None:
        flat: list[EffectivenessSchedule] = []
        for factor in self.factors:
            if not isinstance(factor, EffectivenessSchedule):
                raise ConfigError(
                    f"ProductEffectiveness: {factor!r} is not an EffectivenessSchedule"
                )
            flat.extend(factor.factors if isinstance(factor, ProductEffectiveness) else [factor])
        factors = tuple(f for f in flat if not isinstance(f, NoFault))
        widths = sorted({f.entries for f in factors})
        if len(widths) > 1:
            raise ConfigError(
                f"ProductEffectiveness: the factors have {' and '.join(map(str, widths))} "
                "entries; multiply schedules with the same count (six channels, or one per "
                "rotor)"
            )
        object.__setattr__(self, "factors", factors)

    @property
    def entries(self) -> int:
        return self.factors[0].entries if self.factors else N_CHANNELS

    def at_time(self, t_s: float) -> np.ndarray:
        if not self.factors:
            return ONES
        rho = self.factors[0].at_time(t_s)
        for factor in self.factors[1:]:
            rho = rho * factor.at_time(t_s)
        return rho

    def at_times(self, t_s: np.ndarray) -> np.ndarray:
        rho = np.ones(np.shape(t_s) + (self.entries,))
        for factor in self.factors:
            rho = rho * factor.at_times(t_s)
        return rho

    @property
    def faulted_channels(self) -> tuple[bool, ...]:
        masks = [f.faulted_channels for f in self.factors] or [(False,) * N_CHANNELS]
        return tuple(any(column) for column in zip(*masks, strict=True))

    def change_times(self) -> tuple[tuple[float, ...], ...]:
        per_factor = [f.change_times() for f in self.factors] or [((),) * N_CHANNELS]
        return tuple(
            tuple(sorted(set().union(*column))) for column in zip(*per_factor, strict=True)
        )
