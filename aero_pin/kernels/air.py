"""The air of the vehicle plant in the compiled loop: the body drag, the rotor drag and the
ground effect as one generalised force on the base, added to a stage's acceleration, and the
turbulence's filter recursion (:mod:`aero_pin.vehicle.air` and :mod:`aero_pin.vehicle.dryden`
state the models)."""

from __future__ import annotations

import numpy as np
from numba import njit

GROUND_MIN_HEIGHT_OVER_RADIUS = 0.5
"""Below this rotor height over the ground per rotor radius, z / R, the ground effect's gain is
held at its value there, 1 / (1 - (1/2)^2) = 4/3: the Cheeseman-Bennett formula has its pole
at z / R = 1/4 (an artefact of its method of images), and holding the gain keeps a rotor that
sinks to the ground (or below the plane: no contact is modelled) from a thrust that runs off to
infinity."""


@njit(cache=True, inline="always")
def ground_gain(height_over_radius):
    """The Cheeseman-Bennett thrust ratio ``1 / (1 - (R / (4 z))^2)`` at ``z / R`` (held below
    :data:`GROUND_MIN_HEIGHT_OVER_RADIUS`)."""
    ratio = max(height_over_radius, GROUND_MIN_HEIGHT_OVER_RADIUS)
    x = 0.25 / ratio
    return 1.0 / (1.0 - x * x)


@njit(cache=True, inline="always")
def body_to_world(q, r):
    """The base's rotation (3, 3) into ``r`` from the quaternion xyzw at ``q[3:7]``."""
    x, y, z, w = q[3], q[4], q[5], q[6]
    r[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    r[0, 1] = 2.0 * (x * y - z * w)
    r[0, 2] = 2.0 * (x * z + y * w)
    r[1, 0] = 2.0 * (x * y + z * w)
    r[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    r[1, 2] = 2.0 * (y * z - x * w)
    r[2, 0] = 2.0 * (x * z - y * w)
    r[2, 1] = 2.0 * (y * z + x * w)
    r[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True, inline="always")
def _air_velocity(v, p, air, out):
    """The air-relative velocity (3,) of the base-frame point ``p`` into ``out``: ``v_lin +
    omega x p - air``, all in the base frame."""
    wx, wy, wz = v[3], v[4], v[5]
    out[0] = v[0] + (wy * p[2] - wz * p[1]) - air[0]
    out[1] = v[1] + (wz * p[0] - wx * p[2]) - air[1]
    out[2] = v[2] + (wx * p[1] - wy * p[0]) - air[2]


@njit(cache=True, inline="always")
def _add_force(p, f, tau):
    """``tau += [f ; p x f]``: the force ``f`` (3,) at the base-frame point ``p``."""
    tau[0] += f[0]
    tau[1] += f[1]
    tau[2] += f[2]
    tau[3] += p[1] * f[2] - p[2] * f[1]
    tau[4] += p[2] * f[0] - p[0] * f[2]
    tau[5] += p[0] * f[1] - p[1] * f[0]


@njit(cache=True, inline="always")
def body_drag(v, point, coeff, air, tau):
    """``tau = [F ; point x F]`` (6,), the body drag ``F_i = -c_i |v_i| v_i`` of the
    air-relative velocity of ``point`` (3,) [m] per body axis, ``coeff`` (3,) [N s^2/m^2],
    ``air`` the wind in the base frame (3,) [m/s]."""
    rel = np.empty(3)
    _air_velocity(v, point, air, rel)
    for i in range(3):
        tau[i] = -coeff[i] * abs(rel[i]) * rel[i]
    tau[3] = point[1] * tau[2] - point[2] * tau[1]
    tau[4] = point[2] * tau[0] - point[0] * tau[2]
    tau[5] = point[0] * tau[1] - point[1] * tau[0]


@njit(cache=True, inline="always")
def rotor_drag(v, positions, axes, coeff, speeds, air, tau):
    """``tau += sum_i [F_i ; p_i x F_i]``, the rotor drag of rotors at ``positions`` (n*3,)
    [m] with thrust axes ``axes`` (n*3,) (base frame, row-major): ``F_i = -|w_i| c v_perp``,
    ``v_perp`` the air-relative velocity of the rotor centre off its axis, ``coeff`` c [N
    s^2/m], ``speeds`` w (n,) [rad/s], ``air`` the wind in the base frame (3,) [m/s]."""
    rel, force = np.empty(3), np.empty(3)
    for i in range(speeds.shape[0]):
        p, a = positions[3 * i : 3 * i + 3], axes[3 * i : 3 * i + 3]
        _air_velocity(v, p, air, rel)
        along = rel[0] * a[0] + rel[1] * a[1] + rel[2] * a[2]
        scale = -abs(speeds[i]) * coeff
        for c in range(3):
            force[c] = scale * (rel[c] - along * a[c])
        _add_force(p, force, tau)


@njit(cache=True, inline="always")
def ground_extra(q, r, positions, axes, radius, ground_m, thrust, tau):
    """``tau += sum_i [F_i ; p_i x F_i]``, the ground effect's extra thrust ``F_i = (g_i - 1)
    T_i a_i`` (:func:`ground_gain` at the rotor centre's height over the plane ``ground_m``
    [m] per ``radius`` (n,) [m]); ``q`` the configuration, ``r`` its rotation (3, 3),
    ``thrust`` the rotors' thrusts (n,) [N]."""
    force = np.empty(3)
    for i in range(thrust.shape[0]):
        p, a = positions[3 * i : 3 * i + 3], axes[3 * i : 3 * i + 3]
        extra = (ground_gain(rotor_height(q, r, p, ground_m) / radius[i]) - 1.0) * thrust[i]
        for c in range(3):
            force[c] = extra * a[c]
        _add_force(p, force, tau)


@njit(cache=True, inline="always")
def rotor_height(q, r, p, ground_m):
    """The world height [m] over the plane ``z = ground_m`` of the base-frame point ``p``."""
    return q[2] + r[2, 0] * p[0] + r[2, 1] * p[1] + r[2, 2] * p[2] - ground_m


@njit(cache=True, inline="always")
def wind_in_body(r, wind, out):
    """``R^T wind``: the world-frame ``wind`` (3,) in the base frame."""
    for i in range(3):
        out[i] = r[0, i] * wind[0] + r[1, i] * wind[1] + r[2, i] * wind[2]


@njit(cache=True, inline="always")
def add_base_force(a0, minv, tau, out):
    """``out = a0 + Minv[:, :6] tau``: the acceleration (nv,) with the generalised force
    ``tau`` (6,) on the free-flyer base (its LOCAL frame)."""
    for i in range(out.shape[0]):
        total = a0[i]
        for j in range(6):
            total += minv[i, j] * tau[j]
        out[i] = total


@njit(cache=True)
def filter_series(ad, root_q, c, state, draws, out):
    """The exactly discretised filter run over a block: ``out[n] = c x_n`` for n = 0 .. B
    (out (B + 1, k)), ``x_{n+1} = ad x_n + root_q draws[n]`` (draws (B, s) unit normals); the
    state (s,) is advanced in place to ``x_B``."""
    s = state.shape[0]
    nxt = np.empty(s)
    for n in range(draws.shape[0] + 1):
        for k in range(out.shape[1]):
            total = 0.0
            for j in range(s):
                total += c[k, j] * state[j]
            out[n, k] = total
        if n == draws.shape[0]:
            break
        for i in range(s):
            total = 0.0
            for j in range(s):
                total += ad[i, j] * state[j] + root_q[i, j] * draws[n, j]
            nxt[i] = total
        state[:] = nxt
