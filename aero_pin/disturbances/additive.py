"""How an effectiveness schedule enters the plant: multiplying the input, or added as a signal.

docs/design.md 3.2. Two readings of the same schedule rho(t):

- ``multiplicative`` (physical): the plant applies ``rho(t) * u``, so
  ``xdd = f + g * rho * u + d``. At hover the x and pitch inputs are near zero, so a fault
  there is invisible.
- ``additive`` (the paper's observer test, Figures 2-3): the input is not scaled; instead
  the schedule's *value* mu(t) is added to the acceleration of each channel the schedule
  faults, as a signal in [m/s^2] (x, y, z) or [rad/s^2] (phi, theta, psi), and 0 is added to
  the healthy channels: ``xdd = f + g * u + mask * mu(t) + d``. For eqs (38)-(39) the
  observer then has to track 1 before the onset and the biased sinusoid after it, which is
  the "fault function curve" the paper's observer figures show.

A plant uses one :class:`FaultModel` as ``xdd = f + g * fault.effective_input(t, u) +
fault.additive_accel(t) + disturbance(t)``; in either reading one of the two fault terms is
the identity (``u`` unchanged, or zeros), so the fault is never counted twice.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from aero_pin.disturbances.base import ONES, Disturbance, NoDisturbance, readonly
from aero_pin.disturbances.effectiveness import EffectivenessSchedule, NoFault
from aero_pin.exceptions import ConfigError, UnknownNameError


def _parse_choice(cls: type[StrEnum], name, what: str):
    """The member of ``cls`` called ``name`` (or ``name`` if it is one); UnknownNameError
    names ``what`` and lists the valid values."""
    if isinstance(name, cls):
        return name
    try:
        return cls(name)
    except ValueError:
        valid = ", ".join(repr(r.value) for r in cls)
        raise UnknownNameError(f"unknown {what} {name!r}; valid {what}s: {valid}") from None


class FaultReading(StrEnum):
    """The two readings of an effectiveness schedule (docs/design.md 3.2)."""

    MULTIPLICATIVE = "multiplicative"
    ADDITIVE = "additive"

    @classmethod
    def parse(cls, name: str | FaultReading) -> FaultReading:
        """The reading called ``name``; UnknownNameError lists the valid names."""
        return _parse_choice(cls, name, "fault reading")


@dataclass(frozen=True)
class AdditiveFault(Disturbance):
    """The additive reading of a schedule: ``d(t) = mask * mu(t)``, shape ``(1, 6)``.

    ``mask_i = 1`` on the channels the schedule faults (``schedule.faulted_channels``), 0
    elsewhere, so a healthy channel gets 0, not its healthy value 1. Units: [m/s^2] on x, y,
    z and [rad/s^2] on phi, theta, psi (the schedule's dimensionless value read as an
    acceleration, as the paper's observer test does).

    Attributes:
        schedule: the effectiveness schedule whose value is added.
    """

    schedule: EffectivenessSchedule
    _mask: np.ndarray = field(init=False, repr=False, compare=False)
    _at_time: Callable[[float], np.ndarray] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.schedule, EffectivenessSchedule):
            raise ConfigError(
                f"AdditiveFault.schedule = {self.schedule!r} is not an EffectivenessSchedule"
            )
        mask = readonly(np.asarray(self.schedule.faulted_channels, dtype=float)[None, :])
        object.__setattr__(self, "_mask", mask)
        object.__setattr__(self, "_at_time", self.schedule.scaled_row(mask))

    def at_time(self, t_s: float) -> np.ndarray:
        return self._at_time(t_s)

    def at_times(self, t_s: np.ndarray) -> np.ndarray:
        return self._mask * self.schedule.at_times(t_s)[..., None, :]


class FaultTarget(StrEnum):
    """What the entries of an effectiveness schedule act on (docs/design.md 3.1).

    ``channels``: the paper model's six inputs (U1, U2, U3, tau_x, tau_y, tau_z).
    ``rotors``: rotor k in entry k - 1 (the rotorcraft plants' inputs, one per rotor).

    The two are interchangeable only when every entry is the same at every time: a loss
    of rho on all six channels scales the whole wrench by rho, which is what a loss of rho
    on every rotor does before the thrust limits. Any other schedule has no equivalent on the
    other side, and a plant that would need the conversion refuses it
    (:func:`aero_pin.disturbances.targets.effectiveness_for`).
    """

    CHANNELS = "channels"
    ROTORS = "rotors"

    @classmethod
    def parse(cls, name: str | FaultTarget) -> FaultTarget:
        """The target called ``name``; UnknownNameError lists the valid names."""
        return _parse_choice(cls, name, "fault target")


@dataclass(frozen=True)
class FaultModel:
    """An effectiveness schedule together with how it enters the plant and what it acts on.

    Attributes:
        schedule: rho(t): six entries on channels, one per rotor on rotors
            (:class:`NoFault` by default).
        reading: ``"multiplicative"`` (physical, the default) or ``"additive"`` (the paper's
            observer test); a :class:`FaultReading` or its name.
        acts_on: ``"channels"`` (default) or ``"rotors"``; a :class:`FaultTarget` or its
            name. The additive reading adds channel accelerations, so it acts on channels.
    """

    schedule: EffectivenessSchedule = field(default_factory=NoFault)
    reading: FaultReading = FaultReading.MULTIPLICATIVE
    acts_on: FaultTarget = FaultTarget.CHANNELS
    _additive: Disturbance = field(init=False, repr=False, compare=False)
    _scales_input: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.schedule, EffectivenessSchedule):
            raise ConfigError(
                f"FaultModel.schedule = {self.schedule!r} is not an EffectivenessSchedule"
            )
        reading = FaultReading.parse(self.reading)
        acts_on = FaultTarget.parse(self.acts_on)
        if reading is FaultReading.ADDITIVE and acts_on is FaultTarget.ROTORS:
            raise ConfigError(
                "fault acts_on = 'rotors' is not allowed with reading = 'additive': the "
                "additive reading adds channel accelerations (use acts_on = 'channels')"
            )
        if acts_on is FaultTarget.CHANNELS and self.schedule.entries != 6:
            raise ConfigError(
                f"a fault that acts on channels needs six entries (one per channel); the "
                f"schedule has {self.schedule.entries} (set acts_on = 'rotors' for one entry "
                "per rotor)"
            )
        object.__setattr__(self, "acts_on", acts_on)
        faulted = any(self.schedule.faulted_channels)
        additive = reading is FaultReading.ADDITIVE and faulted
        object.__setattr__(self, "reading", reading)
        object.__setattr__(
            self, "_additive", AdditiveFault(self.schedule) if additive else NoDisturbance()
        )
        object.__setattr__(
            self, "_scales_input", reading is FaultReading.MULTIPLICATIVE and faulted
        )

    @property
    def scales_input(self) -> bool:
        """True when the schedule multiplies the input (multiplicative reading, some fault)."""
        return self._scales_input

    @property
    def additive(self) -> Disturbance:
        """The additive fault term as a disturbance (:class:`NoDisturbance` if multiplicative)."""
        return self._additive

    def effectiveness(self, t_s: float | np.ndarray) -> np.ndarray:
        """The rho that scales the input: rho(t) (multiplicative) or ones (additive).

        Shape ``(6,)`` for a scalar time [s], ``t.shape + (6,)`` for an array.
        """
        if self._scales_input:
            return self.schedule(t_s)
        return ONES if np.ndim(t_s) == 0 else np.ones(np.shape(t_s) + ONES.shape)

    def effective_input(self, t_s: float, u: np.ndarray) -> np.ndarray:
        """The input the plant applies: ``rho(t) * u`` (multiplicative) or ``u`` (additive).

        Args:
            t_s: time [s], a scalar.
            u: virtual inputs, shape ``(N, 6)`` (forces [N], torques [N m]).

        Returns:
            A new array, or ``u`` itself (not a copy) when nothing scales it.
        """
        if self._scales_input:
            return self.schedule.at_time(t_s) * u
        return u

    def additive_accel(self, t_s: float | np.ndarray) -> np.ndarray:
        """The acceleration the fault adds [m/s^2, rad/s^2]: ``mask * mu(t)`` or zeros.

        Shape ``(1, 6)`` for a scalar time, ``t.shape + (1, 6)`` for an array.
        """
        if isinstance(t_s, float | int):
            return self._additive.at_time(float(t_s))
        return self._additive(t_s)
