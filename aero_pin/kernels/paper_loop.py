"""The paper plant's RK4 step and its whole closed loop as compiled kernels.

:func:`rk4_row` is the plant of :mod:`aero_pin.plants.paper` (one classical RK4 step per
control period, input held, time-only forcing at the three stage times). :func:`run_block`
runs the sampled-data loop of :func:`aero_pin.sim.loop.run_closed_loop` on that plant for a
block of samples, every batch member in its own thread (``prange``): per sample, the
observer (from the second sample), the channel law, the log, the plant step, in that order.
A member's numbers never depend on another's, so a batch equals its members bit for bit
whatever the thread count.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from aero_pin.kernels.borrowed import borrowed
from aero_pin.kernels.channel_laws import law_row
from aero_pin.kernels.observers import observer_row

LOG_WIDTH = 36
"""Floats per logged sample and member: x, v, u, s, gamma_hat, gamma_true (six each)."""


@njit(cache=True, inline="always")
def gyroscopic(gyro, x2, i):
    """The Euler term of channel ``i`` of f (0 on x, y, z) [rad/s^2]."""
    if i == 3:
        return x2[4] * gyro[3] * x2[5]
    if i == 4:
        return x2[3] * gyro[4] * x2[5]
    if i == 5:
        return x2[3] * gyro[5] * x2[4]
    return 0.0


@njit(cache=True, inline="always")
def drift_row(gyro, gravity, x2, f):
    """f(x2) = Euler terms + gravity (``-gravity`` on z), written into ``f`` (6,)."""
    for i in range(6):
        f[i] = gyroscopic(gyro, x2, i) + (-gravity if i == 2 else 0.0)


@njit(cache=True)
def drift_batch(gyro, gravity, x2, f):
    """:func:`drift_row` over a batch: ``x2``, ``f`` (N, 6)."""
    for b in range(x2.shape[0]):
        drift_row(gyro, gravity, x2[b], f[b])


@njit(cache=True, inline="always")
def rk4_row(x1, x2, forcing, gyro, h):
    """One RK4 step of ``xdd = gyro(x2) + forcing``, ``forcing`` (3, 6) at t, t + h/2, t + h;
    ``x1``, ``x2`` (6,) advanced in place."""
    k1 = forcing[0].copy()
    mid = x2.copy()
    for i in range(6):
        k1[i] = gyroscopic(gyro, x2, i) + forcing[0, i]
    for i in range(6):
        mid[i] = x2[i] + (0.5 * h) * k1[i]
    k2 = k1.copy()
    for i in range(6):
        k2[i] = gyroscopic(gyro, mid, i) + forcing[1, i]
    for i in range(6):
        mid[i] = x2[i] + (0.5 * h) * k2[i]
    k3 = k1.copy()
    for i in range(6):
        k3[i] = gyroscopic(gyro, mid, i) + forcing[1, i]
    for i in range(6):
        mid[i] = x2[i] + h * k3[i]
    for i in range(6):
        k4 = gyroscopic(gyro, mid, i) + forcing[2, i]
        k23 = k2[i] + k3[i]
        k123 = k1[i] + k23
        x1[i] = x1[i] + h * x2[i] + (h * h / 6.0) * k123
        x2[i] = x2[i] + (h / 6.0) * (k123 + k23 + k4)


@njit(cache=True)
def rk4_batch(x1, x2, forcing, gyro, h):
    """:func:`rk4_row` over a batch: ``x1``, ``x2`` (N, 6) in place, ``forcing`` (3, N, 6)."""
    for b in range(x1.shape[0]):
        rk4_row(x1[b], x2[b], forcing[:, b], gyro, h)


@njit(cache=True, inline="always")
def _stage_forcing(table, rho, j, g, u, out):
    """``table + rho (g u)`` (or ``table + g u`` without a fault table) at the three stages of
    block step ``j``; ``table`` and ``rho`` (count, 3, 6) for one member."""
    for stage in range(3):
        for i in range(6):
            gu = g[i] * u[i]
            if rho.shape[0] > 0:
                gu = rho[j, stage, i] * gu
            out[stage, i] = table[j, stage, i] + gu


@njit(cache=True)
def member_block(
    b,
    k_first,
    k_last,
    n_steps,
    log_every,
    h,
    g,
    gyro,
    gravity,
    law_code,
    law_params,
    obs_code,
    obs_constants,
    obs_state,
    target,
    x1,
    x2,
    f,
    u_prev,
    gamma_hat,
    forcing,
    rho,
    additive,
    log,
):
    """Samples ``k_first..k_last`` of the paper closed loop for member ``b``.

    Args:
        b: the member (index of the batch axis of every (N, ...) argument).
        k_first, k_last: the block's first and last sample (``k_last <= n_steps``).
        n_steps: the run's number of periods (sample ``n_steps`` is logged, not stepped).
        log_every: keep sample k in log row ``k // log_every`` when ``k % log_every == 0``.
        h: control period [s]; g, gyro (6,): input gains and Euler coefficients;
            gravity: [m/s^2].
        law_code, law_params: the channel law and its (N, rows, 6) parameters.
        obs_code, obs_constants, obs_state: the observer, its constants and (N, rows, 6)
            state (advanced in place).
        target: set-points (N, 6). x1, x2, f, u_prev, gamma_hat: the loop's (N, 6) carried
            signals, advanced in place.
        forcing: additive forcing plus gravity at the stage times, (count, 3, M, 6) for the
            block's samples, M = N or 1 (the same for every member); rho: effectiveness,
            (count, 3, M, 6), or (0, 3, 1, 6) for none; additive: the additive term at each
            sample (count, M, 6), for the true gamma.
        log: (rows, N, 36), written at the kept samples.
    """
    # views with no reference count: the members' threads share these arrays, and counting
    # references to them from both cores makes the cores contend for each array's count
    (
        g, gyro, law_params, obs_constants, obs_state, target, x1, x2, f, u_prev, gamma_hat,
        forcing, rho, additive, log,
    ) = borrowed((
        g, gyro, law_params, obs_constants, obs_state, target, x1, x2, f, u_prev, gamma_hat,
        forcing, rho, additive, log,
    ))  # fmt: skip
    e = x1[b].copy()
    e_dot = x1[b].copy()
    zeros = x1[b].copy()
    zeros[:] = 0.0
    u = zeros.copy()
    s = zeros.copy()
    stage = forcing[0, :, 0].copy()
    member_forcing = forcing[:, :, 0 if forcing.shape[2] == 1 else np.int64(b)]
    member_rho = rho[:, :, 0 if rho.shape[2] == 1 else np.int64(b)]
    member_additive = additive[:, 0 if additive.shape[1] == 1 else np.int64(b)]
    for k in range(k_first, k_last + 1):
        j = k - k_first
        if k > 0:
            observer_row(
                obs_code, obs_constants, obs_state[b], x2[b], u_prev[b], f[b], g, gamma_hat[b]
            )
        for i in range(6):
            e[i] = target[b, i] - x1[b, i]
            e_dot[i] = -x2[b, i]
        law_row(law_code, law_params[b], e, e_dot, zeros, f[b], g, gamma_hat[b], u, s)
        if k % log_every == 0:
            row = log[k // log_every, b]
            for i in range(6):
                gamma = member_additive[j, i]
                if member_rho.shape[0] > 0:
                    gamma = (member_rho[j, 0, i] - 1.0) * (g[i] * u[i]) + gamma
                row[i] = x1[b, i]
                row[6 + i] = x2[b, i]
                row[12 + i] = u[i]
                row[18 + i] = s[i]
                row[24 + i] = gamma_hat[b, i]
                row[30 + i] = gamma
        if k == n_steps:
            break
        _stage_forcing(member_forcing, member_rho, j, g, u, stage)
        rk4_row(x1[b], x2[b], stage, gyro, h)
        drift_row(gyro, gravity, x2[b], f[b])
        u_prev[b, :] = u


@njit(parallel=True, cache=True)
def run_block(*args):
    """:func:`member_block` (without its first argument) for every member, in parallel."""
    for b in prange(args[14].shape[0]):
        member_block(b, *args)


@njit(cache=True)
def run_block_serial(*args):
    """:func:`member_block` for every member in turn (for calls off the main thread)."""
    for b in range(args[14].shape[0]):
        member_block(b, *args)
