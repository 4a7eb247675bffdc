"""The vector algebra of the CF4 Lie-group step (:mod:`aero_pin.dynamics.cf4`) as kernels.

The step alternates Pinocchio calls (``integrate``, the stage accelerations) with short
vector combinations of the stage velocities and accelerations; these are the combinations,
one call per stage, written into preallocated rows. The final combinations are sums over
the four stages in order (no BLAS).
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def after_first(h, v, acc, vel, inc):
    """``vel[1] = v + h/2 acc[0]``; the moves ``inc[0] = h/2 v`` (to Q2) and
    ``inc[1] = h/2 vel[1]`` (to Q3)."""
    half = 0.5 * h
    for i in range(v.shape[0]):
        vel[0, i] = v[i]
        vel[1, i] = v[i] + half * acc[0, i]
        inc[0, i] = half * v[i]
        inc[1, i] = half * vel[1, i]


@njit(cache=True)
def after_second(h, v, acc, vel, inc):
    """``vel[2] = v + h/2 acc[1]``; the move ``inc[2] = h vel[2] - h/2 v`` (Q2 to Q4)."""
    half = 0.5 * h
    for i in range(v.shape[0]):
        vel[2, i] = v[i] + half * acc[1, i]
        inc[2, i] = h * vel[2, i] - inc[0, i]


@njit(cache=True)
def after_third(h, v, acc, vel):
    """``vel[3] = v + h acc[2]``."""
    for i in range(v.shape[0]):
        vel[3, i] = v[i] + h * acc[2, i]


@njit(cache=True)
def finish(final, weights, v, acc, vel, moves, v_next):
    """``moves = final @ vel`` (2, nv) and ``v_next = v + weights @ acc``."""
    for i in range(v.shape[0]):
        for r in range(2):
            total = 0.0
            for j in range(4):
                total += final[r, j] * vel[j, i]
            moves[r, i] = total
        total = 0.0
        for j in range(4):
            total += weights[j] * acc[j, i]
        v_next[i] = v[i] + total
