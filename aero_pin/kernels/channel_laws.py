"""The sliding-mode control laws as compiled kernels: NFTSMC (both forms) and the SMC baseline.

The formulas and their derivation are in :mod:`aero_pin.control.nftsmc` and
:mod:`aero_pin.control.smc`; this module is their only implementation. Each law maps one
member's error ``e``, rate error ``e_dot``, reference acceleration ``xdd_ref``, drift ``f``,
gains ``g`` and estimate ``gamma_hat`` (all (6,)) to the virtual input ``u`` and the sliding
variable ``s`` (written into the given (6,) arrays).

Parameter blocks (one (rows, 6) array per member, built by the controller's
``init_state``):

* NFTSMC, rows :data:`NFTSMC_ROWS`: nu, k1, k2, a1 - 1, a2 - 1, alpha, eta / k,
  zeta nu / k, 1 / (k2 a2), k1 a1 / (k2 a2), the power floor, the printed form's floor on
  |e_dot|^(a2-1);
* SMC, rows :data:`SMC_ROWS`: c, eps_sw, k_p.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

NFTSMC_ROWS = (
    "nu",
    "k1",
    "k2",
    "a1m1",
    "a2m1",
    "alpha",
    "eta_over_k",
    "zeta_nu_over_k",
    "c_eq0",
    "c_eq1",
    "floor",
    "d_floor",
)
"""Row names of an NFTSMC parameter block, in order."""
SMC_ROWS = ("c", "eps_sw", "k_p")
"""Row names of an SMC parameter block, in order."""

NFTSMC_STANDARD = 0
NFTSMC_PRINTED = 1
SMC = 2
"""Law codes of :func:`law_row`."""


@njit(cache=True, inline="always")
def maximum(a: float, b: float) -> float:
    """``np.maximum`` of two floats (NaN propagates from either side)."""
    if a != a or b != b:
        return a + b
    return a if a >= b else b


@njit(cache=True, inline="always")
def minimum(a: float, b: float) -> float:
    """``np.minimum`` of two floats (NaN propagates from either side)."""
    if a != a or b != b:
        return a + b
    return a if a <= b else b


@njit(cache=True, inline="always")
def sign(x: float) -> float:
    """``np.sign`` of a float: 1.0, -1.0, +0.0 for either zero (numba's ``np.sign(-0.0)`` is
    -0.0), NaN for NaN."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    if x == 0.0:
        return 0.0
    return x


@njit(cache=True, inline="always")
def nftsmc_row(p, printed, e, e_dot, xdd_ref, f, g, gamma_hat, u, s):
    """Law (27), standard (``printed`` False) or printed form, for one member."""
    for i in range(e.shape[0]):
        ei = e[i]
        edi = e_dot[i]
        pe = abs(ei) ** p[3, i]  # |e|^(a1-1)
        ped = maximum(abs(edi), p[10, i]) ** p[4, i]  # |e_dot|^(a2-1) > 0
        si = ei + p[1, i] * pe * ei + p[2, i] * ped * edi
        abs_s = abs(si)
        pa = abs_s ** p[5, i]  # |s|^alpha
        q = abs_s / maximum(pa, p[10, i])  # |s|^(1-alpha)
        phi_over_k = p[6, i] + p[7, i] / (p[0, i] + q)
        reach = math.copysign(pa, si) / phi_over_k
        if printed:
            ped = maximum(ped, p[11, i])  # max(|e_dot|, eps)^(a2-1)
            reach = reach * p[8, i] / ped
        equivalent = edi / ped * (p[8, i] + p[9, i] * pe)
        u[i] = (xdd_ref[i] - f[i] - gamma_hat[i] + equivalent + reach) / g[i]
        s[i] = si


@njit(cache=True, inline="always")
def smc_row(p, e, e_dot, xdd_ref, f, g, gamma_hat, u, s):
    """``u = (1/g) [xdd_ref - f - gamma_hat + c e_dot + eps_sw sign(s) + k_p s]``."""
    for i in range(e.shape[0]):
        si = p[0, i] * e[i] + e_dot[i]
        u[i] = (
            xdd_ref[i]
            - f[i]
            - gamma_hat[i]
            + p[0, i] * e_dot[i]
            + p[1, i] * sign(si)
            + p[2, i] * si
        ) / g[i]
        s[i] = si


@njit(cache=True, inline="always")
def law_row(code, p, e, e_dot, xdd_ref, f, g, gamma_hat, u, s):
    """The law ``code`` (:data:`NFTSMC_STANDARD`, :data:`NFTSMC_PRINTED`, :data:`SMC`)."""
    if code == SMC:
        smc_row(p, e, e_dot, xdd_ref, f, g, gamma_hat, u, s)
    else:
        nftsmc_row(p, code == NFTSMC_PRINTED, e, e_dot, xdd_ref, f, g, gamma_hat, u, s)


@njit(cache=True)
def law_batch(code, p, e, e_dot, xdd_ref, f, g, gamma_hat):
    """:func:`law_row` over a batch: ``p`` (N, rows, 6), the signals (N, 6), ``g`` (6,);
    returns ``(u, s)``, each (N, 6)."""
    u = np.empty_like(e)
    s = np.empty_like(e)
    law_into(code, p, e, e_dot, xdd_ref, f, g, gamma_hat, u, s)
    return u, s


@njit(cache=True, inline="always")
def law_into(code, p, e, e_dot, xdd_ref, f, g, gamma_hat, u, s):
    """:func:`law_batch` into the given (N, 6) ``u`` and ``s``."""
    for b in range(e.shape[0]):
        law_row(code, p[b], e[b], e_dot[b], xdd_ref[b], f[b], g, gamma_hat[b], u[b], s[b])
