"""Arm-servo metrics: how far the arm fell behind its script, and how long its joints sat at
their torque limit.

A joint is at its limit when its logged torque (``SimResult.extra["arm_torque_n_m"]``, at the
first RK stage of each period) is within :data:`LIMIT_MARGIN` of the scenario's
``[arm_servo] torque_max_n_m`` (relative); the tracking error is the logged reference angles
(``q_arm_ref_rad``) minus the actual ones (``q_arm_rad``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from aero_pin.metrics.rotors import longest_true_run
from aero_pin.sim.result import SimResult

LIMIT_MARGIN = 1e-9
"""A joint torque within this share of the limit counts as at the limit [-]."""


@dataclass(frozen=True)
class ArmServoMetrics:
    """The arm servo of one batch member.

    Attributes:
        tracking_error_max_rad: per joint, the largest ``|q_ref - q|`` [rad].
        torque_peak_n_m: per joint, the largest ``|tau|`` [N m].
        torque_limit_n_m: the joints' torque limit [N m], None without one.
        fraction_at_torque_limit: share of the samples at which some joint is at the limit.
        longest_at_torque_limit_s: the longest stretch some joint stays at it [s].
    """

    tracking_error_max_rad: list[float]
    torque_peak_n_m: list[float]
    torque_limit_n_m: float | None
    fraction_at_torque_limit: float
    longest_at_torque_limit_s: float

    def as_dict(self) -> dict:
        """JSON-ready."""
        return asdict(self)


def arm_servo_metrics(result: SimResult, member: int = 0) -> ArmServoMetrics | None:
    """The arm servo's metrics of batch member ``member``, or None when the result logs no
    servo torques or has no arm joints."""
    extra = result.extra
    if "arm_torque_n_m" not in extra or extra["arm_torque_n_m"].shape[-1] == 0:
        return None
    torque = np.asarray(extra["arm_torque_n_m"][:, member], dtype=float)
    error = np.abs(extra["q_arm_ref_rad"][:, member] - extra["q_arm_rad"][:, member])
    servo = result.require_spec().scenario.arm_servo
    limit = None if servo is None else servo.torque_max_n_m
    at_limit = np.zeros(torque.shape[0], dtype=bool)
    if limit is not None:
        at_limit = (np.abs(torque) >= limit * (1.0 - LIMIT_MARGIN)).any(axis=1)
    dt = float(np.median(np.diff(result.t_s))) if result.t_s.shape[0] > 1 else 0.0
    return ArmServoMetrics(
        tracking_error_max_rad=[float(e) for e in error.max(axis=0)],
        torque_peak_n_m=[float(t) for t in np.abs(torque).max(axis=0)],
        torque_limit_n_m=None if limit is None else float(limit),
        fraction_at_torque_limit=float(at_limit.mean()),
        longest_at_torque_limit_s=longest_true_run(at_limit) * dt,
    )
