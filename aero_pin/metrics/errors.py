"""Whole-vector errors of a run against its set-point: position, attitude, tilt, yaw.

Where :mod:`aero_pin.metrics.tracking` measures one channel at a time, these are the norms
the sweeps judge a run by: the position error ``|p - p_d|`` over (x, y, z) [m], the attitude
error over (roll, pitch, yaw) [rad], the tilt over (roll, pitch) [rad] and ``|yaw error|``
[rad], of one batch member, over the run or from a given time on.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from aero_pin.exceptions import ConfigError
from aero_pin.metrics.rotors import ROTOR_THRUST, ThrustLimits, pinned_rotors
from aero_pin.sim.result import SimResult


def finite_or_none(x: float) -> float | None:
    """``x`` as a float, None when it is not finite (a diverged run)."""
    return float(x) if math.isfinite(x) else None


def rms(x: np.ndarray) -> float:
    """Root mean square of ``x`` (same unit); NaN when ``x`` is empty."""
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else math.nan


@dataclass(frozen=True)
class RunErrors:
    """Errors of one batch member against its set-point (None: not finite, or no samples).

    Attributes:
        complete: False when the run stopped early (diverged).
        peak_position_error_m: max ``|p - p_d|`` [m].
        rms_position_error_m: RMS of ``|p - p_d|`` [m].
        final_position_error_m: ``|p - p_d|`` at the last sample [m].
        peak_attitude_error_rad: max norm of the (roll, pitch, yaw) error [rad].
        rms_attitude_error_rad: its RMS [rad].
        peak_tilt_rad: max norm of the (roll, pitch) error [rad].
        peak_yaw_error_rad: max ``|yaw error|`` [rad].
        rotor_saturated_fraction: share of the samples at which a working rotor is at a
            thrust limit (None without samples).
        rotors_logged: whether the run logs rotor thrusts (without, ``as_dict`` leaves
            ``rotor_saturated_fraction`` out).
    """

    complete: bool
    peak_position_error_m: float | None
    rms_position_error_m: float | None
    final_position_error_m: float | None
    peak_attitude_error_rad: float | None
    rms_attitude_error_rad: float | None
    peak_tilt_rad: float | None
    peak_yaw_error_rad: float | None
    rotor_saturated_fraction: float | None = None
    rotors_logged: bool = False

    def as_dict(self) -> dict:
        """Plain JSON-ready values (``rotor_saturated_fraction`` only when rotors are logged)."""
        out = asdict(self)
        del out["rotors_logged"]
        if not self.rotors_logged:
            del out["rotor_saturated_fraction"]
        return out


def run_errors(
    result: SimResult,
    thrust_limits_n: ThrustLimits | None = None,
    from_s: float | None = None,
    member: int = 0,
) -> RunErrors:
    """Errors of batch member ``member`` against its set-point, over the run or from
    ``from_s`` [s] on.

    Args:
        result: the run.
        thrust_limits_n: the rotors' thrust limits [N], needed when the run logs rotor
            thrusts.
        from_s: the start of the window [s] (None: the whole run).
        member: the batch member.

    Raises:
        ConfigError: the run logs rotor thrusts and no thrust limits are given.
    """
    t = result.t_s
    keep = t >= from_s if from_s is not None else np.ones(t.shape, dtype=bool)
    e = result.x[keep, member, :] - result.target[member]
    pos = np.linalg.norm(e[:, :3], axis=1)
    att = np.linalg.norm(e[:, 3:], axis=1)
    tilt = np.linalg.norm(e[:, 3:5], axis=1)
    saturated, logged = None, ROTOR_THRUST in result.extra
    if logged:
        if thrust_limits_n is None:
            raise ConfigError(
                f"the run logs {ROTOR_THRUST!r}: run_errors needs the rotors' thrust_limits_n"
            )
        pinned = pinned_rotors(result, thrust_limits_n, member)[keep].any(axis=1)
        saturated = float(np.mean(pinned)) if pinned.size else None
    return RunErrors(
        complete=bool(result.complete),
        peak_position_error_m=finite_or_none(pos.max()) if pos.size else None,
        rms_position_error_m=finite_or_none(rms(pos)),
        final_position_error_m=finite_or_none(pos[-1]) if pos.size else None,
        peak_attitude_error_rad=finite_or_none(att.max()) if att.size else None,
        rms_attitude_error_rad=finite_or_none(rms(att)),
        peak_tilt_rad=finite_or_none(tilt.max()) if tilt.size else None,
        peak_yaw_error_rad=finite_or_none(np.abs(e[:, 5]).max()) if e.size else None,
        rotor_saturated_fraction=saturated,
        rotors_logged=logged,
    )
