"""Did a vehicle survive a fault? A stated flight envelope, judged from the onset on.

Survived means, from the onset to the end of the run: the run completes; the position error
stays within ``position_limit_m``, the tilt (roll, pitch) within ``tilt_limit_rad``, the yaw
error within ``yaw_limit_rad``; and no working rotor (effectiveness > 0) sits at a thrust
limit for longer than ``pinned_limit_s`` at a stretch. Also measured: the recovery time (from
the onset until position and tilt are back within ``recovery_position_m`` /
``recovery_tilt_rad`` for good) and the final yaw rate.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from aero_pin.exceptions import ConfigError
from aero_pin.metrics.errors import finite_or_none, run_errors
from aero_pin.metrics.rotors import ROTOR_THRUST, ThrustLimits, longest_true_run, pinned_rotors
from aero_pin.sim.result import SimResult

FINAL_YAW_RATE_WINDOW_S = 0.5
"""The final yaw rate is the mean ``|yaw rate|`` over the run's last this many seconds [s]."""


@dataclass(frozen=True)
class SurvivalEnvelope:
    """The flight envelope a faulty vehicle must stay in (every field > 0).

    Attributes:
        position_limit_m: largest position error [m].
        tilt_limit_rad: largest tilt, the norm of (roll, pitch) error [rad].
        yaw_limit_rad: largest |yaw error| [rad].
        pinned_limit_s: longest stretch a working rotor may sit at a thrust limit [s].
        recovery_position_m: the position band of the recovery time [m].
        recovery_tilt_rad: the tilt band of the recovery time [rad].
    """

    position_limit_m: float = 0.25
    tilt_limit_rad: float = 0.35
    yaw_limit_rad: float = 0.5
    pinned_limit_s: float = 0.5
    recovery_position_m: float = 0.01
    recovery_tilt_rad: float = 0.02

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                raise ConfigError(f"survival envelope {f.name} = {value!r}: need a number > 0")

    @classmethod
    def from_options(cls, options: Mapping[str, Any]) -> SurvivalEnvelope:
        """The envelope named by the fields of ``options`` (other keys are ignored)."""
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in options.items() if k in names})


@dataclass(frozen=True)
class FaultSurvival:
    """The verdict and the figures of one run under a fault (None: not finite, or never).

    Attributes:
        survived: the run stayed within the envelope.
        reason: every limit it broke, "; "-separated (None when it survived).
        complete: False when the run stopped early (diverged).
        peak_position_error_m: after the onset [m].
        peak_tilt_rad: after the onset [rad].
        peak_yaw_error_rad: after the onset [rad].
        final_position_error_m: at the last sample [m].
        recovery_time_s: from the onset until position and tilt are back in the recovery
            bands for good [s] (None: not by the end).
        final_yaw_rate_rad_s: mean |yaw rate| over the last ``FINAL_YAW_RATE_WINDOW_S`` [rad/s].
        longest_pinned_s: the longest stretch a working rotor sat at a thrust limit [s].
        status: the run's status ("ok" or why it stopped).
    """

    survived: bool
    reason: str | None
    complete: bool
    peak_position_error_m: float | None
    peak_tilt_rad: float | None
    peak_yaw_error_rad: float | None
    final_position_error_m: float | None
    recovery_time_s: float | None
    final_yaw_rate_rad_s: float | None
    longest_pinned_s: float
    status: str

    def as_dict(self) -> dict:
        """Plain JSON-ready values."""
        return asdict(self)


def fault_survival(
    result: SimResult,
    onset_s: float,
    envelope: SurvivalEnvelope,
    thrust_limits_n: ThrustLimits | None = None,
) -> FaultSurvival:
    """Batch member 0 of ``result`` judged against ``envelope`` from ``onset_s`` [s] on.

    ``thrust_limits_n``: the rotors' thrust limits [N], needed when the run logs rotor
    thrusts.
    """
    errors = run_errors(result, thrust_limits_n, onset_s)
    t = result.t_s
    after = t >= onset_s
    dt_log = float(t[1] - t[0]) if t.size > 1 else 0.0
    longest = 0.0
    if ROTOR_THRUST in result.extra and thrust_limits_n is not None:  # run_errors checked
        pinned = np.asarray(pinned_rotors(result, thrust_limits_n)[after].any(axis=1))
        longest = longest_true_run(pinned) * dt_log
    reasons = []
    if not result.complete:
        reasons.append(result.status)
    checks = (
        (errors.peak_position_error_m, envelope.position_limit_m, "position error", "m"),
        (errors.peak_tilt_rad, envelope.tilt_limit_rad, "tilt", "rad"),
        (errors.peak_yaw_error_rad, envelope.yaw_limit_rad, "yaw error", "rad"),
    )
    for value, limit, what, unit in checks:
        if value is None or value > limit:
            shown = "not finite" if value is None else f"{value:.3g} {unit}"
            reasons.append(f"{what} {shown} > {limit:g} {unit}")
    if longest > envelope.pinned_limit_s:
        reasons.append(
            f"a rotor at a thrust limit for {longest:.3g} s > {envelope.pinned_limit_s:g} s"
        )
    e = result.x[after, 0, :] - result.target[0]
    outside = (np.linalg.norm(e[:, :3], axis=1) > envelope.recovery_position_m) | (
        np.linalg.norm(e[:, 3:5], axis=1) > envelope.recovery_tilt_rad
    )
    if not result.complete or (outside.size and outside[-1]):
        recovery = None
    elif not outside.any():
        recovery = 0.0
    else:
        last = int(np.flatnonzero(outside)[-1])
        recovery = float(t[after][last + 1] - onset_s)
    psi_rate = result.v[after, 0, 5]
    tail = max(1, int(round(FINAL_YAW_RATE_WINDOW_S / dt_log))) if dt_log else 1
    return FaultSurvival(
        survived=not reasons,
        reason="; ".join(reasons) or None,
        complete=errors.complete,
        peak_position_error_m=errors.peak_position_error_m,
        peak_tilt_rad=errors.peak_tilt_rad,
        peak_yaw_error_rad=errors.peak_yaw_error_rad,
        final_position_error_m=errors.final_position_error_m,
        recovery_time_s=recovery,
        final_yaw_rate_rad_s=finite_or_none(float(np.mean(np.abs(psi_rate[-tail:]))))
        if psi_rate.size
        else None,
        longest_pinned_s=longest,
        status=result.status,
    )
