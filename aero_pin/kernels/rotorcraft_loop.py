"""The rotorcraft closed loop's per-period work around the Pinocchio calls, as two kernels.

:mod:`aero_pin.sim.rotorcraft_loop` runs the sampled-data loop of
:func:`aero_pin.sim.loop.run_closed_loop` on a rotorcraft plant with a built-in cascade and
observer. Per sample it makes two compiled calls and, between them and after, the Pinocchio
calls of the plant:

1. :func:`period_start`: the measured channels of the state and the drift f, the observer
   (from the second sample), the cascade (law, inversion, filter, allocation), the period's
   applied thrusts and stage wrenches, and the sample's log row up to the true uncertainty;
2. (Pinocchio, in Python: the first-stage accelerations, the channel point's acceleration
   and the arm wrench);
3. :func:`period_log`: the true lumped uncertainty and the arm wrench into the log row.

Each kernel calls the kernels the Python loop calls (:mod:`aero_pin.kernels.rotorcraft`,
:mod:`aero_pin.kernels.cascade`, :mod:`aero_pin.kernels.observers`), in the Python loop's
order, so the two loops log the same bits (tested).

Arrays:

* ``sig`` (:data:`SIGNALS`, N, 6): rows :data:`X1`, :data:`X2` (channels), :data:`F` (drift),
  :data:`GAMMA_HAT`, :data:`U` (the virtual input of the last sample, what the observer is
  told next), :data:`S` (sliding variables), :data:`COMMAND` (commanded thrusts [N]) and
  :data:`TARGET` (set-points);
* ``ref`` (3, N, 2): the attitude-reference filter's value, rate and acceleration;
* ``ic``: integers (:data:`OBS_CODE` .. :data:`N_ARM`, then the arm's q indices from
  :data:`ARM_Q`); ``pc``: floats (:data:`GRAVITY` .. :data:`T_MAX`);
* ``log`` (samples, N, 36): x, v, u, s, gamma_hat, gamma_true;
* ``log_extra`` (samples, N, :func:`extra_width`): the plant's logged signals in the order of
  :data:`EXTRA_SIGNALS`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from aero_pin.kernels.cascade import cascade_batch
from aero_pin.kernels.observers import observer_batch
from aero_pin.kernels.paper_loop import drift_batch
from aero_pin.kernels.rotorcraft import (
    base_position_batch,
    channels_batch,
    prepare_batch,
    true_gamma_batch,
)

X1, X2, F, GAMMA_HAT, U, S, COMMAND, TARGET = range(8)
SIGNALS = 8

OBS_CODE, LAW_CODE, FOLD, COM_IS_ORIGIN, BASE_OFFSET, ARM_FROM_STATE, N_ARM = range(7)
ARM_Q = 7
"""Integer constants: the observer's and the law's codes, the fold mode, whether the channel
point is the base origin, whether the logged base position is ``Q - R c_airframe`` (rigid
bodies with an offset CoM), whether the logged arm angles come from the state (else from the
scripted motion), the number of arm joints, and from :data:`ARM_Q` the arm's q indices."""

GRAVITY, MASS = 0, 1
GAIN, GYRO, COM, AIRFRAME_COM, T_MIN, T_MAX = 2, 8, 14, 17, 20, 26
FLOAT_CONSTANTS = 32
"""Float constants: gravity [m/s^2], the rigid body's mass [kg], the nominal input gains and
Euler coefficients (6 each), the channel point and the airframe CoM in the base frame (3
each) [m], the rotor limits (6 each) [N]."""

EXTRA_SIGNALS = (
    ("base_position_m", 3),
    ("base_quaternion_xyzw", 4),
    ("q_arm_rad", -1),
    ("rotor_thrust_n", 6),
    ("rotor_effectiveness", 6),
    ("arm_wrench_body", 6),
    ("attitude_reference_rad", 3),
)
"""The plant's and the cascade's logged signals and their widths (-1: one per arm joint), in
the Python loop's order."""


def extra_columns(n_arm: int) -> dict[str, slice]:
    """The columns of each signal of :data:`EXTRA_SIGNALS` in ``log_extra``."""
    out, start = {}, 0
    for name, width in EXTRA_SIGNALS:
        width = n_arm if width < 0 else width
        out[name] = slice(start, start + width)
        start += width
    return out


def extra_width(n_arm: int) -> int:
    """Floats per sample and member of ``log_extra``."""
    return sum(n_arm if width < 0 else width for _, width in EXTRA_SIGNALS)


_BASE = 0
_QUAT = 3
_Q_ARM = 7
"""Fixed columns of ``log_extra`` (:func:`extra_columns`); the rest follow the arm angles."""


@njit(cache=True)
def period_start(
    k,
    i,
    row,
    ic,
    pc,
    Q,
    V,
    point,
    sig,
    ref,
    poses,
    obs_c,
    obs_state,
    law_p,
    cascade_c,
    allocation_t,
    inertia,
    rho,
    additive,
    torque,
    arm,
    thrust,
    wrench,
    extra,
    log,
    log_extra,
):
    """Sample ``k`` up to the Pinocchio calls (module docstring, step 1).

    Args:
        k: the sample. i: its row in the time-only chunks ``rho`` (C, 3, 6), ``additive``
            (C, 3, M, 6), ``torque`` (C, 3) and ``arm`` (C, 3, 3 n_arm). row: its log row,
            or -1 when it is not logged.
        Q, V: the state (N, nq), (N, nv). point: the channel point's world position and
            velocity (N, 6) when it moves on the airframe, else shape (0, 6).
        poses: out, (N, 13). obs_c, obs_state: the observer's constants and packed state.
        law_p, cascade_c: the law's parameter block and the cascade's constants.
        allocation_t, inertia: the plant's thrust-to-force map (6, nv) and rigid inertia.
        thrust, wrench, extra: out, as :func:`aero_pin.kernels.rotorcraft.prepare_batch`.
    """
    n = Q.shape[0]
    x1, x2, f, gamma_hat = sig[X1], sig[X2], sig[F], sig[GAMMA_HAT]
    channels_batch(Q, V, pc[COM : COM + 3], ic[COM_IS_ORIGIN] != 0, poses, x1, x2)
    if point.shape[0] > 0:
        for b in range(n):
            for j in range(3):
                x1[b, j] = point[b, j]
                x2[b, j] = point[b, 3 + j]
    drift_batch(pc[GYRO : GYRO + 6], pc[GRAVITY], x2, f)
    gain = pc[GAIN : GAIN + 6]
    if k > 0:
        gamma_hat[:] = observer_batch(ic[OBS_CODE], obs_c, obs_state, x2, sig[U], f, gain)
    target = sig[TARGET]
    if row >= 0:
        n_arm = ic[N_ARM]
        aref = _Q_ARM + n_arm + 18
        for b in range(n):
            log_extra[row, b, aref] = ref[0, b, 0]
            log_extra[row, b, aref + 1] = ref[0, b, 1]
            log_extra[row, b, aref + 2] = target[b, 5]
    thrusts, u, s, r, r_rate, r_accel = cascade_batch(
        ic[LAW_CODE], law_p, cascade_c, False, x1, x1, x2, target, ref[0], ref[1], ref[2], f,
        gain, gamma_hat,
    )  # fmt: skip
    sig[COMMAND] = thrusts
    sig[U] = u
    sig[S] = s
    ref[0] = r
    ref[1] = r_rate
    ref[2] = r_accel
    prepare_batch(
        thrusts,
        rho[i],
        pc[T_MIN : T_MIN + 6],
        pc[T_MAX : T_MAX + 6],
        allocation_t,
        additive[i],
        poses,
        pc[COM : COM + 3],
        ic[COM_IS_ORIGIN] != 0,
        ic[FOLD],
        pc[MASS],
        inertia,
        torque[i],
        thrust,
        wrench,
        extra,
    )
    if row >= 0:
        _log_start(i, row, ic, pc, Q, sig, poses, rho, arm, thrust, log, log_extra)


@njit(cache=True)
def _log_start(i, row, ic, pc, Q, sig, poses, rho, arm, thrust, log, log_extra):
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
    rotor = _Q_ARM + n_arm
    for b in range(n):
        for c in range(3):
            log_extra[row, b, _BASE + c] = base[b, c]
        for c in range(4):
            log_extra[row, b, _QUAT + c] = Q[b, 3 + c]
        for j in range(n_arm):
            if ic[ARM_FROM_STATE] != 0:
                log_extra[row, b, _Q_ARM + j] = Q[b, ic[ARM_Q + j]]
            else:
                log_extra[row, b, _Q_ARM + j] = arm[i, 0, j]
        for c in range(6):
            log_extra[row, b, rotor + c] = thrust[b, 0, c]
            log_extra[row, b, rotor + 6 + c] = rho[i, 0, c]


@njit(cache=True)
def period_log(
    row, ic, pc, torque_rows, poses, V, a1, sig, point_accel, arm_wrench, log, log_extra
):
    """The true lumped uncertainty and the arm wrench of a logged sample into its row
    (module docstring, step 3).

    Args:
        torque_rows: the plant's thrusts -> body torques (3, 6). poses: from
            :func:`period_start`. V: velocities (N, nv). a1: first-stage accelerations
            (N, nv). point_accel: the channel point's world acceleration (N, 3) or (0, 3).
        arm_wrench: the arm's reaction on the airframe (N, 6) [N, N m].
    """
    n = V.shape[0]
    gamma = np.empty((n, 6))
    true_gamma_batch(
        poses,
        V,
        a1,
        sig[COMMAND],
        torque_rows,
        pc[GAIN : GAIN + 6],
        pc[GYRO : GYRO + 6],
        pc[GRAVITY],
        pc[COM : COM + 3],
        ic[COM_IS_ORIGIN] != 0,
        point_accel,
        gamma,
    )
    wrench_at = _Q_ARM + ic[N_ARM] + 12
    for b in range(n):
        for c in range(6):
            log[row, b, 30 + c] = gamma[b, c]
            log_extra[row, b, wrench_at + c] = arm_wrench[b, c]
