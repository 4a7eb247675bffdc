"""The loop's log rows: what the compiled period writes of a logged sample.

A logged sample's row is written in two parts, both inlined into the generator
(:mod:`aero_pin.kernels.rotorcraft_generator`): :func:`log_start` after the control law (the
channels x1, x2, the input u, the sliding variable s and the estimate gamma_hat into
``log``; the base position, attitude, arm angles, thrusts, rotor effectiveness and the
measured channels into ``log_extra``, at the columns the integer record holds,
:mod:`aero_pin.kernels.loop_layout`), and :func:`sample_log` after the first stage (the true
lumped uncertainty gamma into ``log``, the arm wrench and the servo torques into
``log_extra``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from aero_pin.kernels.air import body_to_world, ground_gain, rotor_height
from aero_pin.kernels.lie_group import ACC
from aero_pin.kernels.loop_layout import (
    AIRFRAME_COM,
    ARM_FROM_STATE,
    ARM_Q,
    ARM_WRENCH,
    BASE_OFFSET,
    COL_BASE,
    COL_MEAS,
    COL_Q_ARM,
    COL_Q_REF,
    COL_QUAT,
    COL_RHO,
    COL_TAU,
    COL_THRUST,
    COL_THRUST_CMD,
    COL_WRENCH,
    COM,
    COM_IS_ORIGIN,
    COM_OFFSET,
    GAIN,
    GAMMA_HAT,
    GRAVITY,
    GROUND,
    GROUND_EFFECT,
    GYRO,
    KIND,
    LIMITS,
    MEAS,
    N_ARM,
    N_ROTORS,
    POSITION_AT,
    RADIUS_AT,
    TO_COM,
    X1,
    X2,
    S,
    U,
)
from aero_pin.kernels.rotorcraft import (
    MULTIBODY,
    RIGID,
    base_position_batch,
    reaction_from_rnea,
    true_gamma_batch,
)


@njit(cache=True, inline="always")
def log_start(i, row, ic, pc, Q, sig, poses, rho, arm, command, thrust, log, log_extra):
    """The log row of a sample but for the true uncertainty and the arm wrench."""
    n, n_arm = Q.shape[0], ic[N_ARM]
    for b in range(n):
        for c in range(6):
            log[row, b, c] = sig[X1, b, c]
            log[row, b, 6 + c] = sig[X2, b, c]
            log[row, b, 12 + c] = sig[U, b, c]
            log[row, b, 18 + c] = sig[S, b, c]
            log[row, b, 24 + c] = sig[GAMMA_HAT, b, c]
    base = np.empty((n, 3))
    if ic[BASE_OFFSET] != 0:
        base_position_batch(Q, poses, pc[AIRFRAME_COM : AIRFRAME_COM + 3], base)
    else:
        base[:] = Q[:, :3]
    rotor, rho_at, cmd_at = ic[COL_THRUST], ic[COL_RHO], ic[COL_THRUST_CMD]
    seen, meas_at = ic[MEAS], ic[COL_MEAS]
    for b in range(n):
        for c in range(3):
            log_extra[row, b, ic[COL_BASE] + c] = base[b, c]
        for c in range(4):
            log_extra[row, b, ic[COL_QUAT] + c] = Q[b, 3 + c]
        for j in range(n_arm):
            if ic[ARM_FROM_STATE] != 0:
                log_extra[row, b, ic[COL_Q_ARM] + j] = Q[b, ic[ARM_Q + j]]
            else:
                log_extra[row, b, ic[COL_Q_ARM] + j] = arm[i, 0, j]
            log_extra[row, b, ic[COL_Q_REF] + j] = arm[i, 0, j]
        for c in range(ic[N_ROTORS]):
            log_extra[row, b, rotor + c] = thrust[b, 0, c]
            log_extra[row, b, cmd_at + c] = command[b, c]
            log_extra[row, b, rho_at + c] = rho[i, 0, c]
        if ic[GROUND_EFFECT] != 0:
            _log_ground_thrust(row, b, ic, pc, Q[b], thrust[b, 0], log_extra)
        for c in range(6):
            log_extra[row, b, meas_at + c] = sig[seen, b, c]
            log_extra[row, b, meas_at + 6 + c] = sig[seen + 1, b, c]


@njit(cache=True, inline="always")
def _log_ground_thrust(row, b, ic, pc, q, thrust, log_extra):
    """The logged thrusts of member ``b`` with the ground effect's gain at the sample's
    configuration ``q`` (what the rotors make: :func:`aero_pin.kernels.air.ground_gain`)."""
    n = ic[N_ROTORS]
    r = np.empty((3, 3))
    body_to_world(q, r)
    positions = pc[LIMITS + POSITION_AT * n : LIMITS + (POSITION_AT + 3) * n]
    radius = pc[LIMITS + RADIUS_AT * n : LIMITS + (RADIUS_AT + 1) * n]
    for c in range(n):
        height = rotor_height(q, r, positions[3 * c : 3 * c + 3], pc[GROUND])
        log_extra[row, b, ic[COL_THRUST] + c] = thrust[c] * ground_gain(height / radius[c])


@njit(cache=True, inline="always")
def sample_log(
    i, row, ic, pc, input_rows, torque, poses, V, W, rf, sig, command, acom, arm_tau, log,
    log_extra,
):  # fmt: skip
    """The true lumped uncertainty and the arm wrench of a logged sample into its row
    (module docstring), after the first stage.

    Args:
        input_rows: the plant's thrusts -> (U_z, body torques) (4, n). torque: the time-only
            torque chunk (the lumped arm term). poses: from :func:`sample_observe`. V:
            velocities (N, nv). W: the workspaces, with the first-stage accelerations.
        rf: on the multibody plant, the arm reaction's RNEA at the first stage (N, nv), and
            ``acom`` the channel point's world acceleration (else ``acom`` has no rows).
    """
    n, kind = V.shape[0], ic[KIND]
    a1 = np.empty(V.shape)
    for b in range(n):
        a1[b] = W[b, ACC]
    arm_wrench = sig[ARM_WRENCH]
    if kind == RIGID:
        for b in range(n):
            arm_wrench[b, :] = 0.0
            arm_wrench[b, 4] = torque[i, 0]
    elif kind == MULTIBODY:
        to_com = pc[TO_COM : TO_COM + 36].reshape(6, 6)
        for b in range(n):
            reaction_from_rnea(to_com, ic[COM_OFFSET] != 0, rf[b], arm_wrench[b])
    gamma = np.empty((n, 6))
    true_gamma_batch(
        poses,
        V,
        a1,
        command,
        input_rows,
        pc[GAIN : GAIN + 6],
        pc[GYRO : GYRO + 6],
        pc[GRAVITY],
        pc[COM : COM + 3],
        ic[COM_IS_ORIGIN] != 0,
        acom,
        gamma,
    )
    wrench_at, tau_at = ic[COL_WRENCH], ic[COL_TAU]
    for b in range(n):
        for c in range(6):
            log[row, b, 30 + c] = gamma[b, c]
            log_extra[row, b, wrench_at + c] = arm_wrench[b, c]
        for j in range(ic[N_ARM]):  # the first stage's servo torques (zero on a rigid body)
            log_extra[row, b, tau_at + j] = arm_tau[b, j] if kind == MULTIBODY else 0.0
