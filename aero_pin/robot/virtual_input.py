"""Rotor thrusts and the paper's virtual inputs: what the nominal channel model believes thrusts do.

:func:`virtual_input` is paper eq. (6) with the z-row correction (docs/design.md 3.3): the
total thrust along the body z axis, in the world frame, and the body torques of the
allocation matrix. The plants (to report the true lumped uncertainty) and the cascade (to
tell the observer what it commanded) both use it. :func:`matvec` is the batch-exact
matrix-vector product they share.
"""

from __future__ import annotations

import numpy as np

from aero_pin.exceptions import DimensionError


def matvec(matrix: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``matrix @ x`` over leading axes, by products and a last-axis sum.

    ``matrix`` is (r, c) or (..., r, c), ``x`` is (..., c); the result is (..., r). Unlike
    ``@`` (BLAS picks kernels by batch size), every row is rounded the same way for any batch
    size, which keeps a batch equal to its members run alone bit for bit.
    """
    return (x[..., None, :] * matrix).sum(-1)


def as_thrusts(thrust_cmd: np.ndarray, n_rotors: int) -> np.ndarray:
    """``thrust_cmd`` as a float array after checking it is (N, n_rotors) [N]."""
    thrust = np.asarray(thrust_cmd, dtype=float)
    if thrust.ndim != 2 or thrust.shape[1] != n_rotors:
        raise DimensionError(
            f"rotor thrusts have shape {thrust.shape}; need (N, {n_rotors}): a batch axis, "
            f"then rotors 1..{n_rotors} [N]"
        )
    return thrust


def virtual_input(
    thrust_cmd: np.ndarray, R_body_to_world: np.ndarray, allocation: np.ndarray
) -> np.ndarray:
    """The paper's virtual inputs that commanded rotor thrusts amount to, (N, 6), for n rotors.

    ``U_z = allocation[2] @ T`` (the thrusts' body-z force: ``sum_k T_k`` for rotors that
    all point along body z; a tilted rotor counts its z component, the rest of its force is
    outside the nominal model), ``[U1, U2, U3] = U_z R[:, :, 2]`` (eq. 6 with docs/design.md
    3.3: that thrust along the body z axis, in the world frame) and ``[tau_x, tau_y, tau_z] =
    allocation[3:6] @ T`` (body torques about the airframe CoM).

    Args:
        thrust_cmd: rotor thrusts (N, n) [N].
        R_body_to_world: airframe attitudes (N, 3, 3).
        allocation: (6, n) thrusts -> body wrench about the airframe CoM [N, N m per N].

    Returns:
        ``[U1, U2, U3, tau_x, tau_y, tau_z]`` (N, 6) [N, N m].
    """
    thrust = as_thrusts(thrust_cmd, np.shape(allocation)[1])
    rotation = np.asarray(R_body_to_world, dtype=float)
    if rotation.shape != (thrust.shape[0], 3, 3):
        raise DimensionError(
            f"R_body_to_world has shape {rotation.shape}; need ({thrust.shape[0]}, 3, 3)"
        )
    return virtual_input_from_axis(thrust, rotation[:, :, 2], allocation[2:6])


def virtual_input_from_axis(
    thrust: np.ndarray, z_axis_world: np.ndarray, input_rows: np.ndarray
) -> np.ndarray:
    """:func:`virtual_input` given only the body z axis in the world (N, 3) and the rows
    (4, n) of the allocation matrix that make (U_z, tau_x, tau_y, tau_z); no shape checks."""
    u_z = matvec(input_rows[:1], thrust)
    return np.concatenate((u_z * z_axis_world, matvec(input_rows[1:], thrust)), axis=1)
