"""The rotorcraft plants' per-period glue as compiled kernels (:mod:`aero_pin.plants.rotorcraft`).

Everything around the Pinocchio calls: the applied rotor thrusts and the stage wrenches of a
control period (:func:`prepare_batch`), the measured channels of a state
(:func:`channels_batch`) and the true lumped uncertainty (:func:`true_gamma_batch`). The
formulas are documented in
:mod:`aero_pin.plants.rotorcraft` and :mod:`aero_pin.plants.rigid`; this module is their
only implementation. The attitude arithmetic is :mod:`aero_pin.kernels.pose`.

Each function loops over the batch members itself (one call per period, not one per member);
a member's numbers depend on its own rows only. Matrix-vector products are sums from 0.0
over the columns in order.

Fold modes of :func:`prepare_batch` (what a plant does with the additive channel
accelerations and its own time-only terms):

* :data:`FOLD_EXTRA`: they stay base accelerations, returned per stage (the multibody plant
  adds them after its servo);
* :data:`FOLD_RIGID`: a rigid body turns them into the wrench ``[m a_lin, I a_ang]`` at its
  CoM, added to the rotor wrench, plus a body-y torque per stage (the lumped arm term).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from aero_pin.exceptions import DimensionError
from aero_pin.kernels.channel_laws import maximum, minimum
from aero_pin.kernels.pose import (
    body_rates,
    cross,
    euler,
    euler_accelerations,
    euler_rates,
    pose_from_quaternion,
    to_body,
    to_world,
)

FOLD_EXTRA = 0
FOLD_RIGID = 1
TY = 4
"""Index of the body-y torque in a wrench."""


RIGID, RIGID_EXACT, MULTIBODY = 0, 1, 2
"""Rotorcraft plant kinds: what the stage accelerations are made of. ``RIGID``: ABA with the
stage wrench. ``RIGID_EXACT``: ABA with the stage wrench plus the arm's reaction from an RNEA
on the full model. ``MULTIBODY``: ABA and Minv of the full model, then the arm servo."""


@njit(cache=True)
def channels_batch(Q, V, com, com_is_origin, poses, x1, x2):
    """Poses (N, 13) and channels of the states ``Q`` (N, nq), ``V`` (N, nv).

    ``x1``: the point ``com`` of the base frame (world) [m] and the ZYX angles [rad];
    ``x2``: its world velocity [m/s] and the angle rates [rad/s].
    """
    offset = np.empty(3)
    lin = np.empty(3)
    spin = np.empty(3)
    for b in range(Q.shape[0]):
        pose = poses[b]
        pose_from_quaternion(Q[b, 3], Q[b, 4], Q[b, 5], Q[b, 6], pose)
        omega = V[b, 3:6]
        if com_is_origin:
            for i in range(3):
                x1[b, i] = Q[b, i]
            to_world(pose, V[b, 0:3], x2[b, 0:3])
        else:
            to_world(pose, com, offset)
            for i in range(3):
                x1[b, i] = Q[b, i] + offset[i]
            cross(omega, com, spin)
            for i in range(3):
                lin[i] = V[b, i] + spin[i]
            to_world(pose, lin, x2[b, 0:3])
        euler(pose, x1[b, 3:6])
        euler_rates(pose, omega[0], omega[1], omega[2], x2[b, 3:6])


@njit(cache=True)
def _base_accel(pose, d, com, com_is_origin, out):
    """``[R^T d_lin - W d_ang x c ; W d_ang]`` (6,) for channel accelerations ``d`` (6,)."""
    alpha = out[3:6]
    body_rates(pose, d[3], d[4], d[5], alpha)
    lin = out[0:3]
    to_body(pose, d[0:3], lin)
    if not com_is_origin:
        turn = np.empty(3)
        cross(alpha, com, turn)
        for i in range(3):
            lin[i] = lin[i] - turn[i]


@njit(cache=True)
def prepare_batch(
    command,
    rho,
    t_min,
    t_max,
    allocation_t,
    additive,
    poses,
    com,
    com_is_origin,
    fold,
    mass,
    inertia,
    torque,
    thrust,
    wrench,
    extra,
):
    """The applied thrusts and stage wrenches of one control period, every member.

    Args:
        command: the thrusts the rotors make per stage before faults and limits (N, 3, n)
            [N]: the held command itself on ideal rotors, the lagged rotors' thrust on the
            vehicle plant. rho: effectiveness per stage and rotor (3, n).
        t_min, t_max: rotor limits (n,) [N]. allocation_t: thrusts -> generalised force on
            the model (n, nv) (zero on the arm joints).
        additive: channel accelerations per stage (3, M, 6) with M = 1 or N, or (0, 1, 6)
            for none [m/s^2 | rad/s^2]. poses: (N, 13). com, com_is_origin: the airframe CoM
            in the base frame [m].
        fold: :data:`FOLD_EXTRA` or :data:`FOLD_RIGID`; mass [kg], inertia (3, 3) [kg m^2]
            and torque (3,) per stage [N m] are the rigid body's.
        thrust: out, applied thrusts (N, 3, n) [N]. wrench: out, (N, 3, nv) [N, N m].
        extra: out, base accelerations per stage (N, 3, 6) (FOLD_EXTRA; zero without
            additive terms).
    """
    nv = allocation_t.shape[1]
    n_rotors = allocation_t.shape[0]
    if command.shape[2] != n_rotors or rho.shape[1] != n_rotors or thrust.shape[2] != n_rotors:
        raise DimensionError("prepare_batch: command, rho and thrust need one column per rotor")
    accel = np.empty(6)
    for b in range(command.shape[0]):
        for s in range(3):
            for r in range(n_rotors):
                value = maximum(rho[s, r] * command[b, s, r], t_min[r])
                thrust[b, s, r] = minimum(value, t_max[r])
            for c in range(nv):
                total = 0.0
                for r in range(n_rotors):
                    total += thrust[b, s, r] * allocation_t[r, c]
                wrench[b, s, c] = total
            if additive.shape[0] > 0:
                row = b if additive.shape[1] > 1 else 0
                _base_accel(poses[b], additive[s, row], com, com_is_origin, accel)
            else:
                accel[:] = 0.0
            if fold == FOLD_RIGID:
                for i in range(3):
                    wrench[b, s, i] += mass * accel[i]
                for i in range(3):
                    moment = (
                        inertia[i, 0] * accel[3]
                        + inertia[i, 1] * accel[4]
                        + inertia[i, 2] * accel[5]
                    )
                    if i == 1:
                        moment = moment + torque[s]
                    wrench[b, s, 3 + i] += moment
                extra[b, s, :] = 0.0
            else:
                extra[b, s, :] = accel


@njit(cache=True)
def true_gamma_batch(
    poses, V, a1, command, input_rows, gain, gyro, gravity, com, com_is_origin, point, out
):
    """``xdd - f(x2) - g u_virtual`` (N, 6) at the first stage of a period.

    Args:
        poses: (N, 13). V: velocities (N, nv). a1: first-stage accelerations (N, nv).
        command: commanded thrusts (N, n) [N]. input_rows: thrusts -> the paper's (U_z,
            tau_x, tau_y, tau_z) (4, n), allocation rows 2..5.
        gain, gyro: the nominal model's g and Euler coefficients (6,); gravity [m/s^2].
        com, com_is_origin: the measured point in the base frame (used when ``point`` has
            no rows). point: world accelerations (N, >= 3, the first three columns) of a
            measured point that moves on the airframe, or no rows.
        out: (N, 6).
    """
    acc = np.empty(3)
    tmp = np.empty(3)
    tmp2 = np.empty(3)
    linear = np.empty(3)
    rates = np.empty(3)
    angular = np.empty(3)
    for b in range(V.shape[0]):
        pose = poses[b]
        lin, omega, omega_dot = V[b, 0:3], V[b, 3:6], a1[b, 3:6]
        cross(omega, lin, tmp)
        for i in range(3):
            acc[i] = a1[b, i] + tmp[i]
        if not com_is_origin:
            cross(omega, com, tmp)
            cross(omega, tmp, tmp2)  # whirl
            cross(omega_dot, com, tmp)  # tangential
            for i in range(3):
                acc[i] = acc[i] + tmp[i] + tmp2[i]
        euler_rates(pose, omega[0], omega[1], omega[2], rates)
        u_z = 0.0
        for r in range(command.shape[1]):
            u_z += input_rows[0, r] * command[b, r]
        if point.shape[0] > 0:
            for i in range(3):
                linear[i] = point[b, i]
        else:
            to_world(pose, acc, linear)
        euler_accelerations(pose, rates, omega_dot, angular)
        dphi, dth, dpsi = rates[0], rates[1], rates[2]
        for i in range(3):
            drift = -gravity if i == 2 else 0.0
            out[b, i] = linear[i] - drift - gain[i] * (u_z * pose[2 + 3 * i])
        drifts = (gyro[3] * dth * dpsi, gyro[4] * dphi * dpsi, gyro[5] * dphi * dth)
        for i in range(3):
            moment = 0.0
            for r in range(command.shape[1]):
                moment += input_rows[1 + i, r] * command[b, r]
            out[b, 3 + i] = angular[i] - drifts[i] - gain[3 + i] * moment


@njit(cache=True)
def servo_accel(
    a0, minv, q, v, servo, arm_q, arm_v, kp, kd, extra, has_extra, closed_form, torque_max,
    speed_max, tau_out, out,
):  # fmt: skip
    """The multibody plant's servoed acceleration (nv,) from one ABA and its Minv.

    ``a0`` (nv,) is the acceleration with zero arm torque, ``minv`` (nv, nv) the inverse mass
    matrix; the arm torques make the arm accelerations ``a_cmd = servo - k_p q_arm - k_d
    v_arm`` (``servo = a_ref + k_d v_ref + k_p q_ref``, per joint): ``tau = Minv_aa^-1
    (a_cmd - a0_arm)``, ``a = a0 + Minv[:, arm] tau`` (Minv is symmetric, so its arm rows are
    its arm columns), then the additive base accelerations ``extra`` (6,) when ``has_extra``.
    With ``closed_form``, one and two joints are solved in closed form; otherwise (and for
    more joints) by ``np.linalg.solve``. With ``torque_max`` > 0 each joint's torque is
    clipped to ``+-torque_max`` [N m] (then the arm falls behind ``a_cmd``); the torques go
    to ``tau_out`` (n_arm,). With ``speed_max`` > 0 [rad/s] each ``a_cmd`` is first clipped to
    ``[k_d (-speed_max - v), k_d (speed_max - v)]``: a joint nearing the limit approaches it as
    a first-order lag and does not pass it.
    """
    n = arm_v.shape[0]
    r = np.empty(n)
    for j in range(n):
        vj = v[arm_v[j]]
        a_cmd = servo[j] - kp * q[arm_q[j]] - kd * vj
        if speed_max > 0.0:
            a_cmd = min(max(a_cmd, kd * (-speed_max - vj)), kd * (speed_max - vj))
        r[j] = a_cmd - a0[arm_v[j]]
    tau = np.empty(n)
    if closed_form and n == 1:
        tau[0] = r[0] / minv[arm_v[0], arm_v[0]]
    elif closed_form and n == 2:
        i0, i1 = arm_v[0], arm_v[1]
        m00, m01 = minv[i0, i0], minv[i0, i1]
        m10, m11 = minv[i1, i0], minv[i1, i1]
        det = m00 * m11 - m01 * m10
        tau[0] = (m11 * r[0] - m01 * r[1]) / det
        tau[1] = (m00 * r[1] - m10 * r[0]) / det
    else:
        block = np.empty((n, n))
        for a in range(n):
            for b in range(n):
                block[a, b] = minv[arm_v[a], arm_v[b]]
        tau[:] = np.linalg.solve(block, r)
    if torque_max > 0.0:
        for j in range(n):
            tau[j] = min(max(tau[j], -torque_max), torque_max)
    for j in range(n):
        tau_out[j] = tau[j]
    for i in range(out.shape[0]):
        total = a0[i]
        for j in range(n):
            total = total + minv[arm_v[j], i] * tau[j]
        out[i] = total
    if has_extra:
        for i in range(6):
            out[i] += extra[i]


@njit(cache=True)
def base_position_batch(Q, poses, offset, out):
    """The base-link origins (N, 3) [m] of bodies whose configuration's position is the
    point ``offset`` (3,) of the base frame: ``Q[:, :3] - R offset``."""
    turn = np.empty(3)
    for b in range(Q.shape[0]):
        to_world(poses[b], offset, turn)
        for i in range(3):
            out[b, i] = Q[b, i] - turn[i]


@njit(cache=True)
def _matvec6(m, x, out):
    """``out = m @ x[:6]`` for a (6, 6) ``m``, sums from 0.0 over the columns in order."""
    for r in range(6):
        total = 0.0
        for c in range(6):
            total += m[r, c] * x[c]
        out[r] = total


@njit(cache=True)
def twist_at_base(to_base, has_offset, v, out):
    """The airframe twist (6,) moved from its CoM to the base-link origin (the action matrix
    ``to_base`` (6, 6) when ``has_offset``, else unchanged)."""
    if has_offset:
        _matvec6(to_base, v, out)
    else:
        for i in range(6):
            out[i] = v[i]


@njit(cache=True)
def reaction_from_rnea(to_com, has_offset, tau, out):
    """The arm's reaction on the airframe (6,) from the free-flyer's generalised force
    ``tau[:6]`` of an RNEA on the massless-airframe model: ``-tau[:6]`` moved to the
    airframe CoM (``to_com`` (6, 6), the minus sign included, when ``has_offset``)."""
    if has_offset:
        _matvec6(to_com, tau, out)
    else:
        for i in range(6):
            out[i] = -tau[i]
