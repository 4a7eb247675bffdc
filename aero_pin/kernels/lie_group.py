"""The vector algebra of the CF4 Lie-group step (:mod:`aero_pin.dynamics.cf4`) as one kernel.

The step alternates Pinocchio calls (``integrate``, the stage accelerations) with short
vector combinations of the stage velocities and accelerations. :func:`stage` is the
combination after stage ``j``'s acceleration, one call per stage, written into the rows of
one workspace block (rows named below, each of length nv). The final combinations are sums
over the four stages in order (no BLAS).

Constants ``c`` (:data:`CONSTANTS` floats): ``h``, then the two rows of the final moves'
weights (4 each, already times h), then the velocity update's weights (4, times h).
"""

from __future__ import annotations

import numpy as np
from numba import njit

ACC = 0
"""Rows ACC .. ACC + 3: the stage accelerations."""
VEL = 4
"""Rows VEL .. VEL + 3: the stage velocities (VEL is v itself)."""
INC = 8
"""Rows INC .. INC + 2: the moves to Q2 (from q), Q3 (from q) and Q4 (from Q2)."""
MOVE = 11
"""Rows MOVE, MOVE + 1: the two final moves from q."""
V_NEXT = 13
"""Row V_NEXT: the velocity at the end of the step."""
ROWS = 14

FINAL = 1
WEIGHTS = 9
CONSTANTS = 13


def constants(h: float) -> np.ndarray:
    """The constant vector of a step of ``h`` [s] (module docstring)."""
    c = np.empty(CONSTANTS)
    c[0] = h
    c[FINAL : FINAL + 4] = h * np.array([0.25, 1.0 / 6, 1.0 / 6, -1.0 / 12])
    c[FINAL + 4 : FINAL + 8] = h * np.array([-1.0 / 12, 1.0 / 6, 1.0 / 6, 0.25])
    c[WEIGHTS : WEIGHTS + 4] = h / 6.0 * np.array([1.0, 2.0, 2.0, 1.0])
    return c


@njit(cache=True, inline="always")
def stage(j, c, v, a, w):
    """Store stage ``j``'s acceleration ``a`` (nv,) and form what the next Pinocchio calls
    need, for the step from velocity ``v`` (nv,):

    * j = 0: ``vel1 = v + h/2 acc0``; the moves ``h/2 v`` (to Q2) and ``h/2 vel1`` (to Q3);
    * j = 1: ``vel2 = v + h/2 acc1``; the move ``h vel2 - h/2 v`` (Q2 to Q4);
    * j = 2: ``vel3 = v + h acc2``;
    * j = 3: the final moves ``sum_i final[r, i] vel_i`` and ``v_next = v + sum_i weights_i
      acc_i``.
    """
    h = c[0]
    half = 0.5 * h
    nv = v.shape[0]
    for i in range(nv):
        w[ACC + j, i] = a[i]
    if j == 0:
        for i in range(nv):
            w[VEL, i] = v[i]
            w[VEL + 1, i] = v[i] + half * a[i]
            w[INC, i] = half * v[i]
            w[INC + 1, i] = half * w[VEL + 1, i]
    elif j == 1:
        for i in range(nv):
            w[VEL + 2, i] = v[i] + half * a[i]
            w[INC + 2, i] = h * w[VEL + 2, i] - w[INC, i]
    elif j == 2:
        for i in range(nv):
            w[VEL + 3, i] = v[i] + h * a[i]
    else:
        for i in range(nv):
            for r in range(2):
                total = 0.0
                for s in range(4):
                    total += c[FINAL + 4 * r + s] * w[VEL + s, i]
                w[MOVE + r, i] = total
            total = 0.0
            for s in range(4):
                total += c[WEIGHTS + s] * w[ACC + s, i]
            w[V_NEXT, i] = v[i] + total
