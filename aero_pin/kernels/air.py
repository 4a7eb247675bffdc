"""The body drag of the vehicle plant, added to a stage's acceleration
(:mod:`aero_pin.vehicle.air` states the model)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def drag_accel(a0, minv, q, v, point, coeff, wind, out):
    """``a0 + Minv[:, :6] tau``: the acceleration (nv,) with the body drag's generalised force
    ``tau = [F ; point x F]`` on the free-flyer base (its LOCAL frame).

    Args:
        a0: the acceleration without it (nv,). minv: the inverse mass matrix (nv, nv).
        q: the configuration (nq,), the base's quaternion xyzw at 3..6. v: the velocity
            (nv,), the base's linear and angular velocity in its own frame first.
        point: where the drag acts, in the base frame (3,) [m]. coeff: c per body axis (3,)
            [N s^2/m^2]. wind: the wind, world frame (3,) [m/s]. out: the result (nv,).
    """
    x, y, z, w = q[3], q[4], q[5], q[6]
    r = np.empty((3, 3))  # body to world
    r[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    r[0, 1] = 2.0 * (x * y - z * w)
    r[0, 2] = 2.0 * (x * z + y * w)
    r[1, 0] = 2.0 * (x * y + z * w)
    r[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    r[1, 2] = 2.0 * (y * z - x * w)
    r[2, 0] = 2.0 * (x * z - y * w)
    r[2, 1] = 2.0 * (y * z + x * w)
    r[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    wx, wy, wz = v[3], v[4], v[5]
    spin = np.empty(3)  # omega x point
    spin[0] = wy * point[2] - wz * point[1]
    spin[1] = wz * point[0] - wx * point[2]
    spin[2] = wx * point[1] - wy * point[0]
    tau = np.zeros(6)
    for i in range(3):
        air = r[0, i] * wind[0] + r[1, i] * wind[1] + r[2, i] * wind[2]  # R^T wind
        rel = v[i] + spin[i] - air
        tau[i] = -coeff[i] * abs(rel) * rel
    tau[3] = point[1] * tau[2] - point[2] * tau[1]
    tau[4] = point[2] * tau[0] - point[0] * tau[2]
    tau[5] = point[0] * tau[1] - point[1] * tau[0]
    for i in range(out.shape[0]):
        total = a0[i]
        for j in range(6):
            total += minv[i, j] * tau[j]
        out[i] = total
