"""Rotor dynamics of the ``vehicle`` plant: each rotor's speed lags its command.

Per rotor k, the commanded thrust ``T_cmd`` (held over the control period, ZOH) asks for the
speed ``w_cmd = sqrt(T_cmd / k_f)``, clipped to ``[speed_min_rad_s, speed_max_rad_s]``. The
speed follows it as a first-order lag,

    dw/dt = (w_cmd - w) / tau,   tau = time_constant_up_s when w_cmd > w, else
                                       time_constant_down_s,

with the rate clipped to ``+-slew_rad_s2`` when a slew limit is given. With the command
held, the direction cannot change within a period, so the lag is integrated exactly over
it: a ramp at the slew limit while ``|w_cmd - w| > slew tau``, then the exponential
``w_cmd - (w_cmd - w) exp(-t / tau)`` (:func:`aero_pin.kernels.rotor_lag.rotor_speeds`).
The rotor makes ``T = k_f w^2`` (its drag torque ``k_m w^2`` is the sidecar's
``yaw_moment_coeff_m`` times T, as on every rotorcraft plant); the effectiveness fault and the
sidecar's thrust limits then act on that actual thrust, as on the ideal rotors.

``k_f`` [N s^2 / rad^2] is ``thrust_coeff_n_s2``, or, when it is not given, the one that
makes the sidecar's ``thrust_max_n`` at ``speed_max_rad_s`` (per rotor).

A linearised rotor's thrust error decays with the same ``tau`` as its speed
(``dT = 2 k_f w dw``), so ``tau`` is the actuator time constant a controller sees.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from aero_pin.exceptions import ConfigError
from aero_pin.vehicle import tables

DEFAULT_SPEED_MAX_RAD_S = 838.0
"""Default top rotor speed [rad/s]: the RotorS Firefly hexarotor's ``max_rot_velocity``
(rotors_simulator, ``rotors_description/urdf/firefly.xacro``)."""


@dataclass(frozen=True)
class RotorDynamics:
    """The rotors' first-order speed lag (module docstring).

    Attributes:
        time_constant_up_s: tau while the rotor speeds up [s], > 0.
        time_constant_down_s: tau while it slows down [s], > 0.
        speed_max_rad_s: top speed [rad/s], > speed_min_rad_s.
        speed_min_rad_s: idle speed [rad/s], >= 0.
        thrust_coeff_n_s2: k_f, thrust per squared speed [N s^2 / rad^2], > 0; None: the
            one that makes each rotor's thrust_max_n at speed_max_rad_s.
        slew_rad_s2: largest |dw/dt| [rad/s^2], > 0; None: no slew limit.
    """

    time_constant_up_s: float
    time_constant_down_s: float
    speed_max_rad_s: float = DEFAULT_SPEED_MAX_RAD_S
    speed_min_rad_s: float = 0.0
    thrust_coeff_n_s2: float | None = None
    slew_rad_s2: float | None = None

    def __post_init__(self) -> None:
        for name in ("time_constant_up_s", "time_constant_down_s", "speed_max_rad_s"):
            tables.require_number("rotor_dynamics", name, getattr(self, name), positive=True)
        tables.require_number("rotor_dynamics", "speed_min_rad_s", self.speed_min_rad_s, False)
        if not self.speed_min_rad_s < self.speed_max_rad_s:
            raise ConfigError(
                f"[rotor_dynamics] speed_min_rad_s = {self.speed_min_rad_s!r} must be below "
                f"speed_max_rad_s = {self.speed_max_rad_s!r}"
            )
        for name in ("thrust_coeff_n_s2", "slew_rad_s2"):
            value = getattr(self, name)
            if value is not None:
                tables.require_number("rotor_dynamics", name, value, positive=True)

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> RotorDynamics:
        """From a scenario's ``[rotor_dynamics]`` table (keys: the attribute names).

        Raises:
            ConfigError: an unknown key, a missing time constant or a value out of range.
        """
        needs = ("time_constant_up_s", "time_constant_down_s")
        return tables.from_table(cls, "rotor_dynamics", table, needs)

    def to_table(self) -> dict[str, float]:
        """The ``[rotor_dynamics]`` table that gives this (unset options left out)."""
        return tables.to_table(self)

    def thrust_coeffs(self, thrust_max_n: np.ndarray) -> np.ndarray:
        """k_f per rotor (n,) [N s^2 / rad^2] for rotors of top thrust ``thrust_max_n`` (n,)
        [N]."""
        thrust_max_n = np.asarray(thrust_max_n, dtype=float)
        if self.thrust_coeff_n_s2 is not None:
            return np.full(thrust_max_n.shape, float(self.thrust_coeff_n_s2))
        return thrust_max_n / self.speed_max_rad_s**2

    def hover_speeds(self, thrust_n: np.ndarray, thrust_max_n: np.ndarray) -> np.ndarray:
        """The speeds (n,) [rad/s] that make the thrusts ``thrust_n`` (n,) [N], within the
        speed limits."""
        k_f = self.thrust_coeffs(thrust_max_n)
        speed = np.sqrt(np.maximum(np.asarray(thrust_n, dtype=float), 0.0) / k_f)
        return np.clip(speed, self.speed_min_rad_s, self.speed_max_rad_s)
