"""Air of the ``vehicle`` plant: a wind field, and the body's and the rotors' drag in it and
the ground's lift under the rotors.

Wind (``[wind]``): a world-frame velocity [m/s], the same over the whole vehicle, the sum of
a constant ``mean_m_s``, a "1 - cos" gust: along the unit ``gust_direction``, amplitude
``gust_amplitude_m_s``, from ``gust_start_s`` for ``gust_length_s``,

    w_gust(t) = A / 2 (1 - cos(2 pi (t - t0) / L))   for t0 <= t <= t0 + L, else 0,

the discrete gust shape of MIL-F-8785C (3.7.4), in time, and Dryden turbulence
(:mod:`aero_pin.vehicle.dryden`, MIL-F-8785C low altitude) of intensity
``turbulence_w20_m_s`` (the wind at 20 ft; 0: none) at ``turbulence_altitude_m``. Choices:
the frozen field is advected past the vehicle at ``turbulence_airspeed_m_s``, by default the
mean wind's speed: a hovering vehicle stands still in the air mass that the mean wind carries
past it (Taylor's frozen turbulence), so that speed sets the time scales ``L / V``; a vehicle
flying through still air gives its own airspeed. Without a mean wind the speed must be given
(the spectra need ``V > 0``). The longitudinal component u is along the mean wind's
horizontal part (world x when it has none), v horizontal and 90 degrees to its left, w up.
Member m of a batch draws its field from ``(its seed, stream, turbulence_seed)``, a block of
the time grid at a time, the filter state carried over, so a run is the same however it is
split, and the field is read at the stage times (the grid of half control periods).

Body drag (``[aero]``): per body axis i, ``F_i = -c_i |v_i| v_i`` with ``v = R^T (v_p - w)``
the air-relative velocity of the point the position channels measure (the system CoM at the
arm's start on the vehicle plant), in the body frame, and ``c`` the
``body_drag_coeff_n_s2_m2`` [N s^2 / m^2]. The force acts at that point, so it pushes the
vehicle without turning it about its centre of mass (at the arm's start position).

Rotor drag (``[aero]``, after RotorS, rotors_simulator ``gazebo_motor_model.cpp``): per rotor
i, ``F_i = -|w_i| c v_perp_i`` at the rotor centre (so it also turns the vehicle), with
``v_perp_i`` the centre's air-relative velocity off the rotor's axis, ``w_i`` its speed
[rad/s] and ``c`` the ``rotor_drag_coeff_n_s2_m`` [N s^2 / m] (RotorS's
``rotor_drag_coefficient``). The speed is the lagged rotor's with ``[rotor_dynamics]``, else
``sqrt(T_i / k_f)`` of the command within the thrust limits, ``k_f`` the one
``[rotor_dynamics]`` would use by default (the sidecar's ``thrust_max_n`` at 838 rad/s).
An effectiveness fault (a damaged propeller) changes a rotor's thrust, not its speed.

Ground effect (``[aero]``, Cheeseman and Bennett 1955): under a ground plane at world height
``ground_height_m`` (absent: none), each rotor's thrust is divided by ``1 - (R / (4 z))^2``,
``z`` its centre's height over the plane and ``R`` its radius (the rotor sidecar's
``radius_m``), whatever the rotor's tilt. Below ``z / R = 0.5`` the gain is held at its value
there, 4/3 (:data:`aero_pin.kernels.air.GROUND_MIN_HEIGHT_OVER_RADIUS`: the formula's pole is
at 0.25). The gain acts on the thrust force only (the formula is at constant power, so the
rotor's drag torque stays), on top of the thrust limits; the log's ``rotor_thrust_n``
includes it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from aero_pin.exceptions import ConfigError
from aero_pin.vehicle import tables
from aero_pin.vehicle.dryden import MAX_ALTITUDE_M, DrydenSeries, dryden_intensities


def _vector(where: str, value: Any) -> tuple[float, float, float]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        out = ()
    if len(out) != 3 or not all(math.isfinite(v) for v in out):
        raise ConfigError(f"{where} = {value!r} is not allowed: it must be 3 finite numbers")
    return out


@dataclass(frozen=True)
class Wind:
    """The wind field (module docstring).

    Attributes:
        mean_m_s: the constant wind, world frame (3,) [m/s].
        gust_amplitude_m_s: the 1 - cos gust's peak speed [m/s], >= 0 (0: no gust).
        gust_direction: its direction, world frame (3,), normalised here.
        gust_start_s, gust_length_s: when it starts and how long it lasts [s].
        turbulence_w20_m_s: the Dryden turbulence's intensity, the wind at 20 ft [m/s],
            >= 0 (0: no turbulence).
        turbulence_altitude_m: the altitude its scales are taken at [m], 0 < h <= 304.8
            (1000 ft); needed with turbulence.
        turbulence_airspeed_m_s: the speed the frozen field is advected at [m/s], > 0;
            None: the mean wind's speed.
        turbulence_seed: the turbulence's own seed, an integer >= 0 (beside each member's).
    """

    mean_m_s: Sequence[float] = (0.0, 0.0, 0.0)
    gust_amplitude_m_s: float = 0.0
    gust_direction: Sequence[float] = (1.0, 0.0, 0.0)
    gust_start_s: float = 0.0
    gust_length_s: float = 1.0
    turbulence_w20_m_s: float = 0.0
    turbulence_altitude_m: float | None = None
    turbulence_airspeed_m_s: float | None = None
    turbulence_seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean_m_s", _vector("[wind] mean_m_s", self.mean_m_s))
        direction = np.array(_vector("[wind] gust_direction", self.gust_direction))
        norm = float(np.linalg.norm(direction))
        if norm == 0.0:
            raise ConfigError("[wind] gust_direction = [0, 0, 0] has no direction")
        object.__setattr__(self, "gust_direction", tuple(float(d) for d in direction / norm))
        for name in ("gust_amplitude_m_s", "gust_start_s"):
            tables.require_number("wind", name, getattr(self, name), positive=False)
        tables.require_number("wind", "gust_length_s", self.gust_length_s, positive=True)
        self._check_turbulence()

    def _check_turbulence(self) -> None:
        tables.require_number("wind", "turbulence_w20_m_s", self.turbulence_w20_m_s, False)
        seed = self.turbulence_seed
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ConfigError(
                f"[wind] turbulence_seed = {seed!r} is not allowed: it must be an integer >= 0"
            )
        altitude = self.turbulence_altitude_m
        if altitude is not None:
            tables.require_number("wind", "turbulence_altitude_m", altitude, positive=True)
            if altitude > MAX_ALTITUDE_M:
                raise ConfigError(
                    f"[wind] turbulence_altitude_m = {altitude!r} is not allowed: MIL-F-8785C's "
                    f"low-altitude model holds up to {MAX_ALTITUDE_M:g} m (1000 ft)"
                )
        if self.turbulence_airspeed_m_s is not None:
            tables.require_number(
                "wind", "turbulence_airspeed_m_s", self.turbulence_airspeed_m_s, positive=True
            )
        if not self.turbulent:
            return
        if altitude is None:
            raise ConfigError(
                f"[wind] turbulence_w20_m_s = {self.turbulence_w20_m_s!r} needs "
                "turbulence_altitude_m (0 < h <= 304.8 m), the altitude of its scales"
            )
        if self.airspeed_m_s == 0.0:
            raise ConfigError(
                "[wind] turbulence needs an advection speed: give turbulence_airspeed_m_s > 0 "
                "or a mean wind (mean_m_s is [0, 0, 0])"
            )

    @property
    def turbulent(self) -> bool:
        """Dryden turbulence is on."""
        return self.turbulence_w20_m_s > 0

    @property
    def airspeed_m_s(self) -> float:
        """The speed the turbulence is advected at [m/s]: ``turbulence_airspeed_m_s``, or the
        mean wind's speed."""
        if self.turbulence_airspeed_m_s is not None:
            return float(self.turbulence_airspeed_m_s)
        return float(np.linalg.norm(self.mean_m_s))

    def turbulence_axes(self) -> np.ndarray:
        """The world directions of the turbulence's u, v, w as the columns of (3, 3): u along
        the mean wind's horizontal part (world x without one), v to its left, w up."""
        u = np.array([self.mean_m_s[0], self.mean_m_s[1], 0.0])
        norm = float(np.linalg.norm(u))
        u = u / norm if norm > 0 else np.array([1.0, 0.0, 0.0])
        return np.column_stack([u, [-u[1], u[0], 0.0], [0.0, 0.0, 1.0]])

    def turbulence(self, seeds: Sequence[int], step_s: float) -> DrydenSeries:
        """The turbulence of members of seeds ``seeds`` on a grid of step ``step_s`` [s].

        Raises:
            ConfigError: turbulence is off.
        """
        if not self.turbulent or self.turbulence_altitude_m is None:
            raise ConfigError("[wind] has no turbulence (turbulence_w20_m_s = 0)")
        sigma, length = dryden_intensities(self.turbulence_w20_m_s, self.turbulence_altitude_m)
        return DrydenSeries(
            sigma, length, self.airspeed_m_s, self.turbulence_axes(), seeds,
            self.turbulence_seed, step_s,
        )  # fmt: skip

    def stage_velocity(self, seeds: Sequence[int], dt_s: float) -> Any:
        """``fn(t)``: the wind every member feels at times ``t`` (T,) [s] read on the stage
        grid of control period ``dt_s`` [s], (T, M, 3) [m/s], world frame; M = 1 (one wind for
        all) without turbulence, else one per seed of ``seeds``."""
        if not self.turbulent:
            return lambda t: self.velocity(t)[:, None, :]
        series = self.turbulence(seeds, 0.5 * dt_s)
        return lambda t: self.velocity(t)[:, None, :] + series.velocity(t)

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> Wind:
        """From a scenario's ``[wind]`` table."""
        return tables.from_table(cls, "wind", table)

    def to_table(self) -> dict[str, Any]:
        """The ``[wind]`` table that gives this (the seed stays an integer)."""
        return tables.to_table(self) | {"turbulence_seed": int(self.turbulence_seed)}

    def check_run(self, duration_s: float) -> None:
        """Refuse a gust that starts after the run ends.

        Raises:
            ConfigError: naming the gust's start and the run's length.
        """
        if self.gust_amplitude_m_s > 0 and self.gust_start_s >= duration_s:
            raise ConfigError(
                f"[wind] gust_start_s = {self.gust_start_s!r} is not inside the run "
                f"(duration_s = {duration_s!r})"
            )

    def velocity(self, t_s: np.ndarray) -> np.ndarray:
        """The wind at the times ``t_s`` (T,) [s]: (T, 3) [m/s], world frame."""
        t = np.asarray(t_s, dtype=float)
        phase = (t - self.gust_start_s) / self.gust_length_s
        inside = (phase >= 0.0) & (phase <= 1.0)
        gust = np.where(
            inside, 0.5 * self.gust_amplitude_m_s * (1.0 - np.cos(2 * np.pi * phase)), 0.0
        )
        return np.asarray(self.mean_m_s) + gust[:, None] * np.asarray(self.gust_direction)


@dataclass(frozen=True)
class Aero:
    """The body's and the rotors' drag and the ground effect (module docstring).

    Attributes:
        body_drag_coeff_n_s2_m2: c per body axis (3,) [N s^2 / m^2], >= 0.
        rotor_drag_coeff_n_s2_m: the rotor drag's c [N s^2 / m] (force per rotor speed
            [rad/s] per air-relative speed [m/s]), >= 0 (0: none).
        ground_height_m: the ground plane's world height [m], below the vehicle's start;
            None: no ground effect.
    """

    body_drag_coeff_n_s2_m2: Sequence[float] = (0.0, 0.0, 0.0)
    rotor_drag_coeff_n_s2_m: float = 0.0
    ground_height_m: float | None = None

    def __post_init__(self) -> None:
        coeff = _vector("[aero] body_drag_coeff_n_s2_m2", self.body_drag_coeff_n_s2_m2)
        if min(coeff) < 0:
            raise ConfigError(
                f"[aero] body_drag_coeff_n_s2_m2 = {list(coeff)!r} is not allowed: each "
                "must be >= 0"
            )
        object.__setattr__(self, "body_drag_coeff_n_s2_m2", coeff)
        tables.require_number(
            "aero", "rotor_drag_coeff_n_s2_m", self.rotor_drag_coeff_n_s2_m, False
        )
        ground = self.ground_height_m
        if ground is not None and not (
            isinstance(ground, int | float)
            and not isinstance(ground, bool)
            and math.isfinite(ground)
        ):
            raise ConfigError(
                f"[aero] ground_height_m = {ground!r} is not allowed: need a finite number"
            )

    @property
    def body_drag(self) -> bool:
        """The body drags (some coefficient > 0)."""
        return any(c > 0 for c in self.body_drag_coeff_n_s2_m2)

    @property
    def rotor_drag(self) -> bool:
        """The rotors drag."""
        return self.rotor_drag_coeff_n_s2_m > 0

    @property
    def ground_effect(self) -> bool:
        """A ground plane lifts the rotors."""
        return self.ground_height_m is not None

    def check_start(self, height_m: float) -> None:
        """Refuse a ground plane at or above the vehicle's start height ``height_m`` [m].

        Raises:
            ConfigError: naming both heights.
        """
        if self.ground_height_m is not None and self.ground_height_m >= height_m:
            raise ConfigError(
                f"[aero] ground_height_m = {self.ground_height_m!r} is not below the vehicle's "
                f"start (initial position z = {height_m!r} m)"
            )

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> Aero:
        """From a scenario's ``[aero]`` table."""
        return tables.from_table(cls, "aero", table)

    def to_table(self) -> dict[str, Any]:
        """The ``[aero]`` table that gives this."""
        return tables.to_table(self)
