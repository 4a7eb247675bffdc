"""Levant's differentiator and the disturbance observers as compiled kernels.

The observers' equations, discretisations and initialisation are documented in
:mod:`aero_pin.observers.differentiator`, :mod:`aero_pin.observers.fto`,
:mod:`aero_pin.observers.reduced` and :mod:`aero_pin.observers.dob`; this module is their
only implementation. Every observer is one call, :func:`observer_row`: it advances one
member's state block (rows, 6) in place and writes gamma_hat (6,).

Constant vectors (1-D float64, built by each observer's ``kernel_constants``):

* differentiator, :func:`differentiator_constants`: ``[order, inv_n1, log_floor,
  corr_gain_0..n, taylor_1..n]``, where ``corr_gain_i = tau k_i L^((i+1)/(n+1))`` and
  ``taylor_j = tau^j / j!``;
* FTO: ``[decay, input_gain, half_dt, l1, dt_l2, dt_l3, dt_l4, low_m1, high_m1, pow_floor,
  printed_eq22]`` then the differentiator's;
* reduced: ``[dt, direct]`` then the differentiator's;
* DOB: ``[bandwidth, decay, c_u, c_prev, c_now]``.

State blocks (rows of six channels):

* FTO: x2_hat, xe, xe_hat, err, then z_0..z_n (:data:`FTO_Z_ROW` = 4);
* reduced: input integral S, started (1.0 after the first step), err, then z_0..z_n
  (:data:`REDUCED_Z_ROW` = 3);
* DOB: z, w;
* none: one row (unused).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from aero_pin.kernels.channel_laws import sign

NONE = 0
FTO = 1
REDUCED = 2
DOB = 3
"""Observer codes of :func:`observer_row`."""

FTO_Z_ROW = 4
"""First row of the differentiator's z in an FTO state block (after x2_hat, xe, xe_hat, err)."""
REDUCED_Z_ROW = 3
"""First row of z in a reduced-observer state block (after S, started, err)."""
DIFF_HEADER = 3
"""Entries before the per-row gains in a differentiator constant vector."""


def differentiator_constants(
    order: int, lipschitz: float, gains: np.ndarray, dt_s: float, log_floor: float
) -> np.ndarray:
    """The constant vector of the order-``order`` differentiator at sample time ``dt_s``."""
    n = order
    i = np.arange(n + 1)
    corr_gain = dt_s * gains * lipschitz ** ((i + 1) / (n + 1))
    taylor = [dt_s**j / math.factorial(j) for j in range(1, n + 1)]
    return np.concatenate([[float(n), 1.0 / (n + 1), log_floor], corr_gain, taylor])


@njit(cache=True, inline="always")
def differentiator_channel(c, z, err, zrow, i, y):
    """One sample of the discrete differentiator on channel ``i``.

    ``z[zrow + j, i]`` holds z_j and ``err[i]`` e_{k-1}; both are advanced in place to
    ``z_k = Phi z_{k-1} - tau K(e_{k-1})`` and ``e_k = z_0 - y``. ``c`` is a constant vector
    of :func:`differentiator_constants` (its first entries).
    """
    n = int(c[0])
    r = math.exp(math.log(abs(err[i]) + c[2]) * c[1])  # |e|^(1/(n+1))
    sign_e = sign(err[i])
    taylor = DIFF_HEADER + n + 1
    for row in range(n + 1):  # rows ascending: row + j > row still holds z_{k-1}
        power = sign_e  # sig^((n-row)/(n+1))(e) = sign(e) r^(n-row), multiplied out in order
        for _ in range(n - row):
            power = power * r
        value = z[zrow + row, i] - power * c[DIFF_HEADER + row]
        for j in range(1, n + 1 - row):
            value += c[taylor + j - 1] * z[zrow + row + j, i]
        z[zrow + row, i] = value
    err[i] = z[zrow, i] - y


@njit(cache=True, inline="always")
def fto_row(c, st, x2, u_prev, f, g, gamma_hat):
    """The corrected finite-time observer (14)-(22), one sample, one member."""
    diff = c[11:]
    printed = c[10] != 0.0
    for i in range(x2.shape[0]):
        x2_hat = st[0, i] * c[0] + c[1] * (g[i] * u_prev[i])
        xe = x2[i] - x2_hat
        z1_prev = st[FTO_Z_ROW + 1, i]
        differentiator_channel(diff, st, st[3], FTO_Z_ROW, i, xe)
        z1 = st[FTO_Z_ROW + 1, i]
        x_til = st[1, i] - st[2, i]
        log_abs = math.log(abs(x_til) + c[9])
        low = math.exp(log_abs * c[7]) * c[5]
        high = math.exp(log_abs * c[8]) * c[6]
        correction = (low + high + c[4]) * x_til
        xe_hat = (z1_prev + z1) * c[2] + st[2, i] + correction
        st[0, i] = x2_hat
        st[1, i] = xe
        st[2, i] = xe_hat
        gamma_hat[i] = z1 - ((x2_hat if printed else x2[i]) - xe_hat) * c[3] - f[i]


@njit(cache=True, inline="always")
def reduced_row(c, st, x2, u_prev, f, g, gamma_hat):
    """The differentiator-only observer, collapsed (``c[1]`` 0) or direct form."""
    diff = c[2:]
    direct = c[1] != 0.0
    for i in range(x2.shape[0]):
        g_u = g[i] * u_prev[i]
        if direct:
            if st[1, i] == 0.0:
                st[REDUCED_Z_ROW + 1, i] += g_u
            differentiator_channel(diff, st, st[2], REDUCED_Z_ROW, i, x2[i])
            gamma_hat[i] = st[REDUCED_Z_ROW + 1, i] - f[i] - g_u
        else:
            integral = g_u * c[0] + st[0, i]
            st[0, i] = integral
            differentiator_channel(diff, st, st[2], REDUCED_Z_ROW, i, x2[i] - integral)
            gamma_hat[i] = st[REDUCED_Z_ROW + 1, i] - f[i]
        st[1, i] = 1.0


@njit(cache=True, inline="always")
def dob_row(c, st, x2, u_prev, f, g, gamma_hat):
    """The linear first-order DOB, exact for a held input and linear ``f + L x2``."""
    for i in range(x2.shape[0]):
        lx2 = c[0] * x2[i]
        w = lx2 + f[i]
        z = c[1] * st[0, i] - c[2] * (g[i] * u_prev[i]) - c[3] * st[1, i] - c[4] * w
        st[0, i] = z
        st[1, i] = w
        gamma_hat[i] = z + lx2


@njit(cache=True, inline="always")
def observer_row(code, c, st, x2, u_prev, f, g, gamma_hat):
    """Observer ``code`` (:data:`NONE`, :data:`FTO`, :data:`REDUCED`, :data:`DOB`)."""
    if code == FTO:
        fto_row(c, st, x2, u_prev, f, g, gamma_hat)
    elif code == REDUCED:
        reduced_row(c, st, x2, u_prev, f, g, gamma_hat)
    elif code == DOB:
        dob_row(c, st, x2, u_prev, f, g, gamma_hat)
    else:
        gamma_hat[:] = 0.0


@njit(cache=True)
def observer_batch(code, c, st, x2, u_prev, f, g):
    """:func:`observer_row` over a batch: ``st`` (N, rows, 6) advanced in place; returns
    gamma_hat (N, 6)."""
    gamma_hat = np.empty_like(x2)
    observer_into(code, c, st, x2, u_prev, f, g, gamma_hat)
    return gamma_hat


@njit(cache=True)
def observer_into(code, c, st, x2, u_prev, f, g, gamma_hat):
    """:func:`observer_batch` into the given gamma_hat (N, 6)."""
    for b in range(x2.shape[0]):
        observer_row(code, c, st[b], x2[b], u_prev[b], f[b], g, gamma_hat[b])


@njit(cache=True)
def differentiator_batch(c, z, err, y):
    """The differentiator alone over any number of signals: ``z`` (n+1, M), ``err`` and
    ``y`` (M,), advanced in place."""
    for i in range(y.shape[0]):
        differentiator_channel(c, z, err, 0, i, y[i])
