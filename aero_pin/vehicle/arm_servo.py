"""The arm servo of the ``vehicle`` plant: the arm's joints follow their script through a
servo with a bandwidth, a damping and a torque limit.

The servo is the multibody plant's computed-torque servo (docs/design.md 4.13): at every RK
stage it gives each joint the torque that makes its acceleration

    a_cmd = a_ref + k_d (v_ref - v) + k_p (q_ref - q),   k_p = w^2, k_d = 2 zeta w,

on the full free-floating model, so the tracking error e = q_ref - q obeys
``e'' + 2 zeta w e' + w^2 e = 0`` exactly (a second-order response of bandwidth w and
damping zeta), then clips each torque to ``+-torque_max_n_m``. While a torque is clipped the
joint falls behind its script, and the airframe feels the limited torque. A speed limit
``speed_max_rad_s`` clips the commanded acceleration to ``k_d (+-v_max - v)`` first, so a joint
nearing the limit approaches it as a first-order lag of rate ``k_d`` and does not pass it
(the script's faster stretches are then followed late). The log holds the
reference angles (``q_arm_ref_rad``), the actual ones (``q_arm_rad``) and the torques
(``arm_torque_n_m``, at the first RK stage of each period).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from aero_pin.vehicle import tables

DEFAULT_BANDWIDTH_RAD_S = 50.0
"""The multibody plant's servo bandwidth [rad/s] (chosen there: it only corrects drift)."""


@dataclass(frozen=True)
class ArmServo:
    """The arm servo (module docstring).

    Attributes:
        bandwidth_rad_s: w [rad/s], > 0.
        damping: zeta, > 0 (1: critically damped).
        torque_max_n_m: the joints' torque limit [N m], > 0; None: no limit.
        speed_max_rad_s: the joints' speed limit [rad/s], > 0; None: no limit.
    """

    bandwidth_rad_s: float = DEFAULT_BANDWIDTH_RAD_S
    damping: float = 1.0
    torque_max_n_m: float | None = None
    speed_max_rad_s: float | None = None

    def __post_init__(self) -> None:
        for name in ("bandwidth_rad_s", "damping", "torque_max_n_m", "speed_max_rad_s"):
            value = getattr(self, name)
            if name in ("torque_max_n_m", "speed_max_rad_s") and value is None:
                continue
            tables.require_number("arm_servo", name, value, positive=True)

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> ArmServo:
        """From a scenario's ``[arm_servo]`` table."""
        return tables.from_table(cls, "arm_servo", table)

    def to_table(self) -> dict[str, Any]:
        """The ``[arm_servo]`` table that gives this."""
        return tables.to_table(self)
