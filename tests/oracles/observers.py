"""Levant's differentiator and the observers in numpy (what the compiled kernels replaced)."""

from __future__ import annotations

import math

import numpy as np

from aero_pin.observers import FiniteTimeObserver, LinearDOB, ReducedObserver
from aero_pin.observers.differentiator import _LOG_FLOOR, DifferentiatorState
from aero_pin.observers.fto import _POW_FLOOR, FTOState
from aero_pin.observers.reduced import ReducedState


def differentiator_step(diff, state, y, dt_s):
    """One sample of ``diff`` (a LevantDifferentiator): ``z = Phi z - tau K(e)``."""
    n = diff.order
    i = np.arange(n + 1)
    corr_gain = dt_s * diff.gains * diff.lipschitz ** ((i + 1) / (n + 1))
    err = state.err
    r = np.exp(np.log(np.abs(err) + _LOG_FLOOR) * (1.0 / (n + 1)))
    z = state.z
    sig = np.empty(z.shape)
    sig[-1] = np.sign(err)
    for row in range(n - 1, -1, -1):
        sig[row] = sig[row + 1] * r
    sig *= corr_gain.reshape((n + 1,) + (1,) * err.ndim)
    new = z - sig
    for j in range(1, n + 1):
        new[:-j] += (dt_s**j / math.factorial(j)) * z[j:]
    return DifferentiatorState(new, new[0] - y)


class FTOOracle(FiniteTimeObserver):
    """The finite-time observer's step in numpy."""

    def step(self, state, x2, u_prev, f, g, timing):
        dt_s = timing.dt_s
        gn = self.gains
        x2_hat = state.x2_hat * math.exp(-gn.l1 * dt_s)
        x2_hat = x2_hat + (-math.expm1(-gn.l1 * dt_s) / gn.l1) * (g * u_prev)
        xe = x2 - x2_hat
        diff = differentiator_step(self.differentiator, state.diff, xe, dt_s)
        z1 = diff.z[1]
        x_til = state.xe - state.xe_hat
        log_abs = np.log(np.abs(x_til) + _POW_FLOOR)
        low = np.exp(log_abs * (gn.low_exponent - 1.0)) * (dt_s * gn.l3)
        high = np.exp(log_abs * (gn.high_exponent - 1.0)) * (dt_s * gn.l4)
        correction = (low + high + dt_s * gn.l2) * x_til
        xe_hat = (state.diff.z[1] + z1) * (dt_s / 2.0) + state.xe_hat + correction
        gamma_hat = z1 - ((x2_hat if self.printed_eq22 else x2) - xe_hat) * gn.l1 - f
        return FTOState(x2_hat, xe, xe_hat, diff), gamma_hat


class ReducedOracle(ReducedObserver):
    """The differentiator-only observer's step in numpy."""

    def step(self, state, x2, u_prev, f, g, timing):
        dt_s = timing.dt_s
        g_u = g * u_prev
        if self.form == "collapsed":
            integral = g_u * dt_s + state.input_integral
            diff = differentiator_step(self.differentiator, state.diff, x2 - integral, dt_s)
            return ReducedState(integral, diff, True), diff.z[1] - f
        diff_prev = state.diff
        if not state.started:
            z = diff_prev.z.copy()
            z[1] += g_u
            diff_prev = diff_prev._replace(z=z)
        diff = differentiator_step(self.differentiator, diff_prev, x2, dt_s)
        return ReducedState(state.input_integral, diff, True), diff.z[1] - f - g_u


class DOBOracle(LinearDOB):
    """The linear DOB's step in numpy."""

    def step(self, state, x2, u_prev, f, g, timing):
        dt_s = timing.dt_s
        bw = self.bandwidth_rad_s
        x = bw * dt_s
        decay = math.exp(-x)
        c_u = -math.expm1(-x)
        c_prev = c_u / x - decay
        lx2 = bw * x2
        w = lx2 + f
        z = decay * state.z - c_u * (g * u_prev) - c_prev * state.w - (c_u - c_prev) * w
        return state._replace(z=z, w=w), z + lx2
