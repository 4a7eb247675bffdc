"""The rotors' first-order speed lag, integrated exactly over a held command
(:mod:`aero_pin.vehicle.rotor_dynamics` states the model)."""

from __future__ import annotations

import math

from numba import njit

STAGE_OFFSETS = (0.0, 0.5, 1.0)
"""The RK stage times of a period, as fractions of it (the speed is continuous, so the end
stage takes the end value itself)."""


@njit(cache=True, inline="always")
def lagged_speed(w0, w_cmd, tau, slew, t):
    """The speed [rad/s] ``t`` [s] after ``w0`` under the held command ``w_cmd``: a ramp at
    ``slew`` [rad/s^2] (0: none) while ``|w_cmd - w| > slew tau``, then
    ``w_cmd - (w_cmd - w) exp(-t / tau)``."""
    gap = w_cmd - w0
    size = abs(gap)
    if slew > 0.0 and size > slew * tau:
        direction = 1.0 if gap > 0.0 else -1.0
        ramp_s = (size - slew * tau) / slew
        if t <= ramp_s:
            return w0 + direction * slew * t
        return w_cmd - direction * slew * tau * math.exp(-(t - ramp_s) / tau)
    return w_cmd - gap * math.exp(-t / tau)


@njit(cache=True)
def rotor_stages_batch(
    command, speed, k_f, speed_min, speed_max, tau_up, tau_down, slew, h, stage_thrust
):
    """One period of every member's rotors under the held commanded thrusts.

    Args:
        command: commanded thrusts (N, n) [N]. speed: the rotor speeds at the period's start
            (N, n) [rad/s]; advanced in place to its end. k_f: thrust coefficients (n,)
            [N s^2/rad^2]. speed_min, speed_max: (n,) [rad/s]. tau_up, tau_down: the time
            constants [s]. slew: |dw/dt| limit [rad/s^2] (0: none). h: the period [s].
        stage_thrust: out, the rotors' thrust k_f w^2 at the stage times (N, 3, n) [N].
    """
    for b in range(command.shape[0]):
        for r in range(command.shape[1]):
            w_cmd = math.sqrt(max(command[b, r], 0.0) / k_f[r])
            w_cmd = min(max(w_cmd, speed_min[r]), speed_max[r])
            w0 = speed[b, r]
            tau = tau_up if w_cmd > w0 else tau_down
            for s in range(3):
                w = lagged_speed(w0, w_cmd, tau, slew, STAGE_OFFSETS[s] * h)
                stage_thrust[b, s, r] = k_f[r] * w * w
            speed[b, r] = lagged_speed(w0, w_cmd, tau, slew, h)
