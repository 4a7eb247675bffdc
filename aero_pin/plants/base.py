"""The plant interface every simulation uses, and the nominal channel model controllers know.

A plant integrates its own state over one control period with the input held (ZOH) and
reports the six channel states ``x1`` (positions [m], roll/pitch/yaw [rad]) and ``x2``
(their rates) plus the true lumped uncertainty ``gamma`` of the nominal model
``xdd = f(x2) + g u + gamma``, so an observer's error is always measurable.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np

from aero_pin.exceptions import DimensionError
from aero_pin.kernels.paper_loop import drift_batch
from aero_pin.params import ChannelVehicle
from aero_pin.robot.loader import AerialRobot
from aero_pin.timing import Timing

_GYRO_PAIRS = ((4, 5), (3, 5), (3, 4))
"""The rate pairs of the roll, pitch and yaw Euler terms."""


@dataclass(frozen=True, eq=False)
class ChannelModel:
    """The nominal model of eqs (4)-(6), corrected (docs/design.md 3.3; J_r = 0, 3.13).

    ``xdd = f(x2) + g * u`` with
    ``f = [0, 0, -g, (Iyy - Izz)/Ixx th_d psi_d, (Izz - Ixx)/Iyy phi_d psi_d,
    (Ixx - Iyy)/Izz phi_d th_d]`` and ``g = [1/m_T, 1/m_T, 1/m_T, 1/Ixx, 1/Iyy, 1/Izz]``.

    Attributes:
        input_gain: g (6,) [1/kg, 1/(kg m^2)].
        gyro_coeff: the three Euler coefficients, padded to (6,) [-].
        gravity_m_s2: g on the z channel [m/s^2].
    """

    input_gain: np.ndarray
    gyro_coeff: np.ndarray
    gravity_m_s2: float
    gravity_offset: np.ndarray = field(init=False, repr=False)
    """f's constant part: -g on z, (6,) [m/s^2] (read-only)."""
    _pick: np.ndarray = field(init=False, repr=False)
    _gyro: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # f = (x2 @ A) * (x2 @ B) + offset with A, B selecting (and scaling) the rate pairs:
        # one matrix product instead of per-channel indexing keeps the hot path short.
        pick = np.zeros((6, 12))
        for channel, (i, j) in zip((3, 4, 5), _GYRO_PAIRS, strict=True):
            pick[i, channel] = self.gyro_coeff[channel]
            pick[j, 6 + channel] = 1.0
        offset = np.zeros(6)
        offset[2] = -self.gravity_m_s2
        for arr in (pick, offset):
            arr.setflags(write=False)
        object.__setattr__(self, "_gyro", np.ascontiguousarray(self.gyro_coeff, dtype=float))
        object.__setattr__(self, "_pick", pick)
        object.__setattr__(self, "gravity_offset", offset)

    def gyroscopic(self, x2: np.ndarray) -> np.ndarray:
        """The Euler terms of f alone (f without gravity), (N, 6) [rad/s^2; 0 on x, y, z].

        Each column of the selection matrix has one non-zero entry, so the matrix product is
        exact (no rounding from summation order) for any batch size.
        """
        pairs = x2 @ self._pick
        return pairs[:, :6] * pairs[:, 6:]

    @classmethod
    def from_params(cls, params: ChannelVehicle) -> ChannelModel:
        """The model of the paper's vehicle: total mass m_T, Table 1 inertia."""
        ixx, iyy, izz = params.inertia_kg_m2
        m = params.total_mass_kg
        gain = np.array([1 / m, 1 / m, 1 / m, 1 / ixx, 1 / iyy, 1 / izz])
        gyro = np.array([0, 0, 0, (iyy - izz) / ixx, (izz - ixx) / iyy, (ixx - iyy) / izz])
        for arr in (gain, gyro):
            arr.setflags(write=False)
        return cls(gain, gyro, params.gravity_m_s2)

    def drift(self, x2: np.ndarray) -> np.ndarray:
        """f(x2), shape (N, 6) [m/s^2 | rad/s^2] (the compiled
        :func:`aero_pin.kernels.paper_loop.drift_batch`, the same products as
        :meth:`gyroscopic`)."""
        x2 = np.asarray(x2, dtype=float)
        if x2.ndim != 2 or x2.shape[1] != 6:  # the kernel indexes unchecked
            raise DimensionError(f"x2 has shape {x2.shape}; need (N, 6)")
        out = np.empty(x2.shape)
        drift_batch(self._gyro, float(self.gravity_m_s2), x2, out)
        return out


StateT = TypeVar("StateT")
"""A plant's state type (opaque to the loop: built by ``initial_state``, read by ``channels``)."""


class Plant(ABC, Generic[StateT]):
    """A plant driven by the six virtual inputs u (N, 6) at a fixed control rate.

    Generic in its state: ``PaperPlant`` is a ``Plant[PaperState]``.
    """

    name: str
    nominal: ChannelModel
    robot: AerialRobot | None = None
    """The multibody robot a rotorcraft plant flies; None for the paper's channel model."""
    timing: Timing
    """The control period and run length the plant was built for (its time tables cover
    ``timing.n_steps`` periods; the closed loop refuses any other step)."""

    @property
    def dt_s(self) -> float:
        """The control period the plant integrates over [s]."""
        return self.timing.dt_s

    @abstractmethod
    def initial_state(self, x1: np.ndarray, x2: np.ndarray) -> StateT:
        """The plant state for channel positions ``x1`` and rates ``x2``, each (N, 6)."""

    @abstractmethod
    def channels(self, state: StateT) -> tuple[np.ndarray, np.ndarray]:
        """The measured channel positions and rates ``(x1, x2)``, each (N, 6)."""

    @abstractmethod
    def step(self, state: StateT, k: int, u: np.ndarray) -> StateT:
        """The state one control period after sample ``k``, with ``u`` held."""

    @abstractmethod
    def true_gamma(self, state: StateT, k: int, u: np.ndarray) -> np.ndarray:
        """The true ``gamma = xdd - f(x2) - g u`` at sample ``k`` with input ``u``, (N, 6)."""

    def log_extra(self, state: StateT, k: int, u: np.ndarray) -> dict[str, np.ndarray]:
        """Plant-specific signals to log at sample ``k``: name -> (N, m) array.

        The rotorcraft plants log the signals of :mod:`aero_pin.plants.signals` (names,
        widths and units declared there). The default logs nothing.
        """
        return {}

    @property
    def runs_compiled(self) -> bool:
        """Whether the compiled loops may run this plant's period in place of calling
        :meth:`step` (each plant kind says so itself; a user's plant: False)."""
        return False
