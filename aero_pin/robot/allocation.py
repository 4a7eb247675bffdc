"""Rotor allocation: six thrusts to the body wrench they produce.

Column k of the allocation matrix A is the wrench of unit thrust on rotor k, about the
airframe CoM, in the body frame::

    A[:, k] = [n_k ; (p_k - c) x n_k + s_k k_m n_k]

with n_k the rotor's thrust axis, p_k its centre, c the airframe CoM, s_k its spin and k_m
the reaction-torque coefficient [m]. Then ``wrench = A @ T``, order [fx fy fz tx ty tz],
[N] and [N m]. The paper's inputs (under eq. 1) are rows 2..5: U_z, U_phi, U_theta, U_psi.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from aero_pin.exceptions import DimensionError

PAPER_ROWS = (2, 3, 4, 5)
"""Rows of the allocation matrix that are the paper's U_z, U_phi, U_theta, U_psi."""


def allocation_matrix(
    positions_m: ArrayLike,
    axes: ArrayLike,
    spins: ArrayLike,
    yaw_moment_coeff_m: float,
    about_point_m: ArrayLike | None = None,
) -> np.ndarray:
    """Allocation matrix (6, n) from the rotor layout.

    Args:
        positions_m: rotor centres in the body frame, shape (n, 3) [m].
        axes: unit thrust axes in the body frame, shape (n, 3).
        spins: +1 / -1 per rotor, shape (n,).
        yaw_moment_coeff_m: k_m [m].
        about_point_m: the point moments are taken about (the airframe CoM), (3,) [m].

    Returns:
        A with ``wrench_in_body = A @ thrusts_n``.
    """
    positions_m = np.asarray(positions_m, dtype=float)
    axes = np.asarray(axes, dtype=float)
    spins = np.asarray(spins, dtype=float)
    n = positions_m.shape[0]
    if positions_m.shape != (n, 3) or axes.shape != (n, 3) or spins.shape != (n,):
        raise DimensionError(
            f"allocation_matrix: positions {positions_m.shape}, axes {axes.shape}, spins "
            f"{spins.shape}; need (n, 3), (n, 3), (n,)"
        )
    c = np.zeros(3) if about_point_m is None else np.asarray(about_point_m, dtype=float)
    moments = np.cross(positions_m - c, axes) + yaw_moment_coeff_m * spins[:, None] * axes
    return np.vstack([axes.T, moments.T])


def paper_inputs(allocation: np.ndarray, thrusts_n: np.ndarray) -> np.ndarray:
    """The paper's (U_z, U_phi, U_theta, U_psi) [N, N m, N m, N m] for given thrusts."""
    return allocation[list(PAPER_ROWS)] @ np.asarray(thrusts_n, dtype=float)
