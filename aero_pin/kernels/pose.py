"""ZYX Euler kinematics of one attitude as compiled kernels (:mod:`aero_pin.dynamics.attitude`).

The same arithmetic as :class:`aero_pin.dynamics.attitude.Pose`, operation for operation, so
a kernel and the Python class give the same bits. A pose is a (13,) array: the rotation
body -> world row-major (entries 0..8), then sin(theta), cos(theta), sin(phi), cos(phi)
(:data:`SIN_THETA` .. :data:`COS_PHI`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

POSE_SIZE = 13
SIN_THETA, COS_THETA, SIN_PHI, COS_PHI = 9, 10, 11, 12
_SMALLEST = math.ulp(0.0)


@njit(cache=True)
def pose_from_quaternion(x, y, z, w, pose):
    """Fill ``pose`` (13,) from the unit quaternion (x, y, z, w)."""
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    r21, r22 = 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)
    pose[0] = 1.0 - 2.0 * (yy + zz)
    pose[1] = 2.0 * (xy - wz)
    pose[2] = 2.0 * (xz + wy)
    pose[3] = 2.0 * (xy + wz)
    pose[4] = 1.0 - 2.0 * (xx + zz)
    pose[5] = 2.0 * (yz - wx)
    pose[6] = 2.0 * (xz - wy)
    pose[7] = r21
    pose[8] = r22
    cth = math.sqrt(r21 * r21 + r22 * r22)
    if cth == 0.0:  # |theta| = pi/2: inf downstream (a diverged run), not an exception
        cth = _SMALLEST
    pose[SIN_THETA] = -pose[6]
    pose[COS_THETA] = cth
    pose[SIN_PHI] = r21 / cth
    pose[COS_PHI] = r22 / cth


@njit(cache=True)
def euler(pose, out):
    """(phi, theta, psi) [rad] into ``out`` (3,)."""
    out[0] = math.atan2(pose[7], pose[8])
    out[1] = math.atan2(pose[SIN_THETA], pose[COS_THETA])
    out[2] = math.atan2(pose[3], pose[0])


@njit(cache=True)
def euler_rates(pose, p, q, r, out):
    """``eta_dot = W^-1 omega`` [rad/s] into ``out`` (3,)."""
    a = pose[SIN_PHI] * q + pose[COS_PHI] * r
    out[0] = p + pose[SIN_THETA] / pose[COS_THETA] * a
    out[1] = pose[COS_PHI] * q - pose[SIN_PHI] * r
    out[2] = a / pose[COS_THETA]


@njit(cache=True)
def body_rates(pose, dphi, dtheta, dpsi, out):
    """``omega = W eta_dot`` [rad/s] into ``out`` (3,)."""
    out[0] = dphi - pose[SIN_THETA] * dpsi
    out[1] = pose[COS_PHI] * dtheta + pose[7] * dpsi
    out[2] = -pose[SIN_PHI] * dtheta + pose[8] * dpsi


@njit(cache=True)
def euler_accelerations(pose, rates, omega_dot, out):
    """``eta_dd = W^-1 (omega_dot - W_dot eta_dot)`` [rad/s^2] into ``out`` (3,)."""
    dphi, dth, dpsi = rates[0], rates[1], rates[2]
    sph, cph, sth, cth = pose[SIN_PHI], pose[COS_PHI], pose[SIN_THETA], pose[COS_THETA]
    b0 = omega_dot[0] + cth * dth * dpsi
    b1 = omega_dot[1] + sph * dphi * dth - (cph * cth * dphi - sph * sth * dth) * dpsi
    b2 = omega_dot[2] + cph * dphi * dth + (sph * cth * dphi + cph * sth * dth) * dpsi
    euler_rates(pose, b0, b1, b2, out)


@njit(cache=True)
def to_world(pose, v, out):
    """``R v`` into ``out`` (3,)."""
    a, b, c = v[0], v[1], v[2]
    out[0] = pose[0] * a + pose[1] * b + pose[2] * c
    out[1] = pose[3] * a + pose[4] * b + pose[5] * c
    out[2] = pose[6] * a + pose[7] * b + pose[8] * c


@njit(cache=True)
def to_body(pose, v, out):
    """``R^T v`` into ``out`` (3,)."""
    a, b, c = v[0], v[1], v[2]
    out[0] = pose[0] * a + pose[3] * b + pose[6] * c
    out[1] = pose[1] * a + pose[4] * b + pose[7] * c
    out[2] = pose[2] * a + pose[5] * b + pose[8] * c


@njit(cache=True)
def cross(a, b, out):
    """``a x b`` into ``out`` (3,)."""
    a0, a1, a2, b0, b1, b2 = a[0], a[1], a[2], b[0], b[1], b[2]
    out[0] = a1 * b2 - a2 * b1
    out[1] = a2 * b0 - a0 * b2
    out[2] = a0 * b1 - a1 * b0


@njit(cache=True)
def poses_of(Q, poses):
    """The pose of each configuration row (quaternion at columns 3..6) into ``poses``
    (N, 13)."""
    for b in range(Q.shape[0]):
        pose_from_quaternion(Q[b, 3], Q[b, 4], Q[b, 5], Q[b, 6], poses[b])


def new_poses(n: int) -> np.ndarray:
    """An (n, 13) pose buffer."""
    return np.empty((n, POSE_SIZE))
