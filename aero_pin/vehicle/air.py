"""Air of the ``vehicle`` plant: a wind field and the body's drag in it.

Wind (``[wind]``): a world-frame velocity [m/s], the sum of a constant ``mean_m_s`` and a
"1 - cos" gust: along the unit ``gust_direction``, amplitude ``gust_amplitude_m_s``, from
``gust_start_s`` for ``gust_length_s``,

    w_gust(t) = A / 2 (1 - cos(2 pi (t - t0) / L))   for t0 <= t <= t0 + L, else 0,

the discrete gust shape of MIL-F-8785C (3.7.4), in time.

Body drag (``[aero]``): per body axis i, ``F_i = -c_i |v_i| v_i`` with ``v = R^T (v_p - w)``
the air-relative velocity of the point the position channels measure (the system CoM at the
arm's start on the vehicle plant), in the body frame, and ``c`` the
``body_drag_coeff_n_s2_m2`` [N s^2 / m^2]. The force acts at that point, so it pushes the
vehicle without turning it about its centre of mass (at the arm's start position).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from aero_pin.exceptions import ConfigError
from aero_pin.vehicle import tables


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
    """

    mean_m_s: Sequence[float] = (0.0, 0.0, 0.0)
    gust_amplitude_m_s: float = 0.0
    gust_direction: Sequence[float] = (1.0, 0.0, 0.0)
    gust_start_s: float = 0.0
    gust_length_s: float = 1.0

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

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> Wind:
        """From a scenario's ``[wind]`` table."""
        return tables.from_table(cls, "wind", table)

    def to_table(self) -> dict[str, Any]:
        """The ``[wind]`` table that gives this."""
        return tables.to_table(self)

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
    """The body's drag (module docstring).

    Attributes:
        body_drag_coeff_n_s2_m2: c per body axis (3,) [N s^2 / m^2], >= 0.
    """

    body_drag_coeff_n_s2_m2: Sequence[float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        coeff = _vector("[aero] body_drag_coeff_n_s2_m2", self.body_drag_coeff_n_s2_m2)
        if min(coeff) < 0:
            raise ConfigError(
                f"[aero] body_drag_coeff_n_s2_m2 = {list(coeff)!r} is not allowed: each "
                "must be >= 0"
            )
        object.__setattr__(self, "body_drag_coeff_n_s2_m2", coeff)

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> Aero:
        """From a scenario's ``[aero]`` table."""
        return tables.from_table(cls, "aero", table)

    def to_table(self) -> dict[str, Any]:
        """The ``[aero]`` table that gives this."""
        return tables.to_table(self)
