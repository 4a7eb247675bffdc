"""Rotor allocation: six thrusts to the body wrench they produce.

Column k of the allocation matrix A is the wrench of unit thrust on rotor k, about the
airframe CoM, in the body frame::

    A[:, k] = [n_k ; (p_k - c) x n_k + s_k k_m n_k]

with n_k the rotor's thrust axis, p_k its centre, c the airframe CoM, s_k its spin and k_m
the reaction-torque coefficient [m]. Then ``wrench = A @ T``, order [fx fy fz tx ty tz],
[N] and [N m]. The paper's inputs (under eq. 1) are rows 2..5: U_z, U_phi, U_theta, U_psi.

What the matrix allows is read off its rank, its torque rows scaled to N by the longest rotor
arm (:func:`length_scale_m`): rank 4 on thrust and the torques for a flyable multirotor
(:func:`require_controllable`), rank 6 for one whose rotors also push sideways on their own
(:func:`pushes_sideways`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from aero_pin.exceptions import DimensionError, RobotModelError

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


CONTROL_ROWS = (2, 3, 4, 5)
"""The allocation rows a multirotor must control: thrust along body z and the three torques."""

RANK_TOLERANCE = 1e-9
"""Relative singular-value threshold of the rank check (of the largest singular value)."""


def length_scale_m(positions_m: np.ndarray, com_m: np.ndarray) -> float:
    """The longest rotor arm from the airframe CoM [m] (1 when every rotor sits on it): what
    the torque rows are divided by so that every row of the allocation is in N."""
    arms = np.linalg.norm(np.asarray(positions_m) - np.asarray(com_m), axis=1)
    return float(arms.max()) if arms.size and arms.max() > 0 else 1.0


def allocation_rank(
    allocation: np.ndarray, length_scale: float = 1.0, rows: tuple[int, ...] = CONTROL_ROWS
) -> int:
    """Rank of the allocation's ``rows`` (``allocation`` (6, n), rows ``[fx fy fz tx ty tz]``),
    its torque rows divided by ``length_scale`` [m] (:func:`length_scale_m`) so that the rows
    compare in N; singular values within :data:`RANK_TOLERANCE` of the largest count as zero."""
    scale = np.array([1.0] * 3 + [1.0 / length_scale] * 3)[list(rows)]
    matrix = np.asarray(allocation, dtype=float)[list(rows)] * scale[:, None]
    singular = np.linalg.svd(matrix, compute_uv=False)
    if singular.size == 0 or singular[0] == 0:
        return 0
    return int(np.sum(singular > RANK_TOLERANCE * singular[0]))


def control_rank(allocation: np.ndarray, length_scale: float = 1.0) -> int:
    """Rank of the allocation's thrust and torque rows (:data:`CONTROL_ROWS`): four when the
    rotors control thrust, roll, pitch and yaw (:func:`allocation_rank`)."""
    return allocation_rank(allocation, length_scale, CONTROL_ROWS)


ALL_ROWS = (0, 1, 2, 3, 4, 5)
"""Every row of the allocation, the lateral force included."""


def pushes_sideways(allocation: np.ndarray, length_scale: float = 1.0) -> bool:
    """Whether the rotors make a lateral force independently of thrust and torques (the
    allocation has rank 6: tilted rotors, as the hextilt's), so that a level hover and one
    tilted to cancel the side force are different problems (:func:`allocation_rank`)."""
    return allocation_rank(allocation, length_scale, ALL_ROWS) == 6


def require_controllable(allocation: np.ndarray, length_scale: float, where: str) -> None:
    """Refuse a rotor layout whose thrusts cannot produce every combination of thrust, roll,
    pitch and yaw torque (:func:`control_rank` must be 4).

    Raises:
        RobotModelError: naming the rank and the rotor count.
    """
    rank = control_rank(allocation, length_scale)
    if rank < len(CONTROL_ROWS):
        raise RobotModelError(
            f"{where}: the {allocation.shape[1]} rotors' allocation has rank {rank} on thrust "
            "and the three torques; need 4 (the rotors cannot control thrust, roll, pitch and "
            "yaw independently: check the rotor count, positions, axes and spins)"
        )
