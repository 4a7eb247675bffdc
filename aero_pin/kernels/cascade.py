"""The rotorcraft cascade as compiled kernels: errors, inversion, reference filter, allocation.

The formulas and the filter's design are in :mod:`aero_pin.control.cascade`; this module is
their only implementation. One sample is two halves around the inner channel law:

1. :func:`errors_batch`: the six channels' errors against the set-points, roll and pitch
   against the filtered references of the previous sample, and the references' acceleration
   fed forward, ``(e, e_dot, xdd_ref)``;
2. the channel law ``(u, s)``: :func:`aero_pin.kernels.channel_laws.law_batch` for the NFTSMC
   and the SMC, or a user's ``Controller.compute`` in Python;
3. :func:`finish_batch`: ``u - w`` (the feed-forward), the inversion to the thrust and the
   tilt commands, the allocation (the least-norm one clipped to the rotor limits, or the
   fault-aware one: :func:`allocate_at`), the reference
   filter's exact step and its acceleration, and the virtual inputs the thrusts amount to at
   the measured attitude, plus ``w`` (what the observer is told).

:func:`cascade_batch` is the three in one compiled call for the built-in laws; a controller
that runs in Python is called between :func:`errors_batch` and :func:`finish_batch`, so the
cascade's maths exists once whichever law sits inside. The per-element maths is in scalar
functions (``*_at``), which the helpers behind :class:`~aero_pin.control.cascade.CascadeLaw`'s
public methods (``attitude_command``, ``filter_step``, ``thrust_axis``, ...) share.

Each half loops over the batch members itself, reading and writing row ``b`` of the batch
arrays, rather than calling a row kernel per member: numba takes a reference to every array
argument of every call (two atomic operations each), which for the dozen arrays of a cascade
row cost more than the row's maths. A member's numbers still depend on its own row only.
The batch kernels check their arrays' shapes first (:class:`DimensionError`), since they
index rows unchecked.

Every operation is the one the numpy cascade wrote, in its order: the matrix-vector products
are sums from ``0.0`` over the columns in order, as ``matvec``'s ``(x * M).sum(-1)``;
``maximum`` and ``minimum`` propagate NaN as ``np.maximum`` and ``np.minimum`` do.

The cascade's constants are one ``(CONSTANT_ROWS, max(n, 6))`` block for n rotors, built by
:func:`pack_constants`: rows :data:`PINV` .. ``PINV + 3`` the least-norm allocation's columns
(U_z, tau_x, tau_y, tau_z -> n thrusts), rows :data:`INPUTS` .. ``INPUTS + 3`` the
allocation's rows of the paper's inputs (thrusts -> U_z along body z, and the body torques;
for tilted rotors U_z is the thrusts' body-z component), :data:`T_MIN` and :data:`T_MAX` the rotor
limits (each in the first n columns), row :data:`SCALARS` the filter's designed frequency, the
control period, the tilt limit, a flag for the tilt-acceleration limit and its roll and pitch
values, row :data:`COUNT` the rotor count n (checked against the thrust arrays), and row
:data:`VEHICLE` the vehicle model the cascade tells its observer through
(:mod:`aero_pin.kernels.told_input`; all zero when it has none), rows :data:`ALLOCATION`
and :data:`LEVELS` the fault-aware allocation's switch, row weights and priority levels (all
zero: the least-norm allocation), and, when that allocation holds the lateral force (a
vehicle whose rotors push sideways: :func:`aero_pin.control.allocation.holds_lateral`), its
weight and level in the same rows (column :data:`LATERAL_WEIGHT`, level column 4), the
allocation's fx and fy rows in rows :data:`LATERAL` .. ``LATERAL + 1`` and the lateral force
the healthy least-norm commands make per demand, (2, 4), in rows :data:`LATERAL_MAP` ..
``LATERAL_MAP + 1``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from aero_pin.exceptions import DimensionError
from aero_pin.kernels import allocation
from aero_pin.kernels.channel_laws import law_into, maximum, minimum

PINV = 0
INPUTS = 4
T_MIN = 8
T_MAX = 9
SCALARS = 10
COUNT = 11
VEHICLE = 12
ALLOCATION = 13
LEVELS = 14
LATERAL = 15
LATERAL_MAP = 17
CONSTANT_ROWS = 19
"""Rows of the constant block (module docstring)."""

OMEGA = 0
DT = 1
MAX_TILT = 2
HAS_LIMIT = 3
LIMIT = 4
"""Columns of the scalar row: filter_rad_s, dt_s, max_tilt_rad, 1.0 if the tilt-acceleration
limit applies (else 0.0), then its roll and pitch values [rad/s^2]."""

FAULT_AWARE = 0
WEIGHTS = 1
LATERAL_WEIGHT = 5
"""Columns of the allocation row: 1.0 for the fault-aware allocation (else 0.0), the weights
of U_z, tau_x, tau_y, tau_z inside a level, then the lateral force's weight (0: not held); the
levels row holds their priority levels, then the lateral force's
(:mod:`aero_pin.kernels.allocation`)."""


def pack_constants(
    pinv: np.ndarray,
    input_rows: np.ndarray,
    t_min: np.ndarray,
    t_max: np.ndarray,
    filter_rad_s: float,
    dt_s: float,
    max_tilt_rad: float,
    accel_limit: np.ndarray | None,
    vehicle: np.ndarray | None = None,
    fault_aware: tuple[np.ndarray, np.ndarray] | None = None,
    lateral: tuple[np.ndarray, np.ndarray, float, int] | None = None,
) -> np.ndarray:
    """The constant block (module docstring) of a cascade, read-only.

    Args:
        pinv: (n, 4) least-norm allocation (U_z, tau_x, tau_y, tau_z) -> thrusts.
        input_rows: (4, n) allocation rows 2..5, thrusts -> (U_z, tau_x, tau_y, tau_z).
        t_min, t_max: (n,) rotor limits [N] (or one number each).
        filter_rad_s, dt_s, max_tilt_rad: the filter's frequency, the period, the tilt limit.
        accel_limit: (2,) roll and pitch reference-acceleration limits, or None.
        vehicle: the vehicle row (:func:`aero_pin.kernels.told_input.vehicle_row`), or None for
            no vehicle model.
        fault_aware: the fault-aware allocation's row weights (4,) and priority levels (4,),
            or None for the least-norm allocation.
        lateral: with ``fault_aware``, the lateral force it holds: the allocation's fx, fy
            rows (2, n), the healthy least-norm commands' lateral force per demand (2, 4),
            its weight [1/N] and level; None when it is not held.
    """
    pinv = np.asarray(pinv, dtype=float)
    n = pinv.shape[0]
    if pinv.shape != (n, 4) or np.shape(input_rows) != (4, n):
        raise DimensionError(
            f"pack_constants: pinv {pinv.shape} and input rows {np.shape(input_rows)}; need "
            "(n, 4) and (4, n) for n rotors"
        )
    block = np.zeros((CONSTANT_ROWS, max(n, LATERAL_WEIGHT + 1)))
    block[PINV : PINV + 4, :n] = pinv.T
    block[INPUTS : INPUTS + 4, :n] = input_rows
    block[T_MIN, :n] = np.broadcast_to(t_min, (n,))
    block[T_MAX, :n] = np.broadcast_to(t_max, (n,))
    block[COUNT, 0] = n
    block[SCALARS, OMEGA] = filter_rad_s
    block[SCALARS, DT] = dt_s
    block[SCALARS, MAX_TILT] = max_tilt_rad
    if accel_limit is not None:
        block[SCALARS, HAS_LIMIT] = 1.0
        block[SCALARS, LIMIT : LIMIT + 2] = accel_limit
    if vehicle is not None:
        block[VEHICLE, : len(vehicle)] = vehicle
    if fault_aware is not None:
        block[ALLOCATION, FAULT_AWARE] = 1.0
        block[ALLOCATION, WEIGHTS : WEIGHTS + 4] = fault_aware[0]
        block[LEVELS, :4] = fault_aware[1]
        if lateral is not None:
            block[LATERAL : LATERAL + 2, :n] = lateral[0]
            block[LATERAL_MAP : LATERAL_MAP + 2, :4] = lateral[1]
            block[ALLOCATION, LATERAL_WEIGHT] = lateral[2]
            block[LEVELS, 4] = lateral[3]
    block.setflags(write=False)
    return block


# -- per element ---------------------------------------------------------------------------


@njit(cache=True)
def attitude_command_at(tilt, u1, u2, u3, yaw):
    """``(U_z, phi_d, theta_d)`` from the position virtual inputs at the measured yaw, the
    angles clipped to ``tilt``."""
    thrust = math.sqrt(u1 * u1 + u2 * u2 + u3 * u3)
    s = math.sin(yaw)
    c = math.cos(yaw)
    sin_phi = (u1 * s - u2 * c) / maximum(thrust, 1e-9)
    phi = math.asin(minimum(maximum(sin_phi, -1.0), 1.0))
    theta = math.atan2(u1 * c + u2 * s, u3)
    return (
        thrust,
        minimum(maximum(phi, -tilt), tilt),
        minimum(maximum(theta, -tilt), tilt),
    )


@njit(cache=True)
def filter_omega_at(omega, has_limit, limit, ref, command):
    """The filter's frequency: the designed ``omega``, lowered to ``sqrt(limit / gap)`` for a
    large ``gap = |command - ref|`` when ``has_limit``."""
    if not has_limit:
        return omega
    gap = maximum(abs(command - ref), 1e-300)
    return minimum(omega, math.sqrt(limit / gap))


@njit(cache=True)
def filter_step_at(omega, has_limit, limit, dt, ref, ref_rate, command):
    """The critically damped filter over one sample ``dt``, exactly: ``(ref, ref_rate)``."""
    omega = filter_omega_at(omega, has_limit, limit, ref, command)
    a = ref - command
    b = ref_rate + omega * a
    decay = math.exp(-omega * dt)
    moved = a + b * dt
    return command + moved * decay, (b - omega * moved) * decay


@njit(cache=True)
def reference_accel_at(omega, has_limit, limit, ref, ref_rate, command):
    """The filter's acceleration at ``(ref, ref_rate)``."""
    omega = filter_omega_at(omega, has_limit, limit, ref, command)
    return omega * omega * (command - ref) - 2.0 * omega * ref_rate


@njit(cache=True)
def thrust_axis_at(phi, theta, psi):
    """The body z axis in the world (third column of the ZYX rotation)."""
    c0 = math.cos(phi)
    c1 = math.cos(theta)
    c2 = math.cos(psi)
    s0 = math.sin(phi)
    s1 = math.sin(theta)
    s2 = math.sin(psi)
    cf_ct = c0 * c1
    sp_sf = s2 * s0
    cp_sf = c2 * s0
    st_cf = s1 * c0
    return c2 * st_cf + sp_sf, s2 * st_cf - cp_sf, cf_ct


# -- one sample over a batch ---------------------------------------------------------------


@njit(cache=True, inline="always")
def check_rows(a, n, width):
    """Raise DimensionError unless ``a`` is ``(n, width)`` (the kernels index rows unchecked)."""
    if a.shape[0] != n or a.shape[1] != width:
        raise DimensionError(
            "the cascade's batch arrays must be (N, 6), the thrusts (N, n rotors), the "
            "filter's (N, 2), N alike"
        )


@njit(cache=True, inline="always")
def rotor_count(c):
    """The rotor count n of the constant block ``c`` (row :data:`COUNT`)."""
    return int(c[COUNT, 0])


@njit(cache=True)
def errors_batch(x1, x2, target, ref, ref_rate, ref_accel):
    """``(e, e_dot, xdd_ref)`` (N, 6): ``target - x1``, ``-x2`` and 0, except on roll and
    pitch: the filtered references ``ref - x1``, ``ref_rate - x2`` and ``ref_accel`` (N, 2)."""
    n = x1.shape[0]
    e = np.empty((n, 6))
    e_dot = np.empty((n, 6))
    xdd_ref = np.empty((n, 6))
    errors_into(x1, x2, target, ref, ref_rate, ref_accel, e, e_dot, xdd_ref)
    return e, e_dot, xdd_ref


@njit(cache=True, inline="always")
def errors_into(x1, x2, target, ref, ref_rate, ref_accel, e, e_dot, xdd_ref):
    """:func:`errors_batch` into the given (N, 6) arrays."""
    n = x1.shape[0]
    check_rows(x1, n, 6)
    check_rows(x2, n, 6)
    check_rows(target, n, 6)
    check_rows(e, n, 6)
    check_rows(e_dot, n, 6)
    check_rows(xdd_ref, n, 6)
    check_rows(ref, n, 2)
    check_rows(ref_rate, n, 2)
    check_rows(ref_accel, n, 2)
    for b in range(n):
        for i in range(6):
            e[b, i] = target[b, i] - x1[b, i]
            e_dot[b, i] = -x2[b, i]
            xdd_ref[b, i] = 0.0
        for j in range(2):
            e[b, 3 + j] = ref[b, j] - x1[b, 3 + j]
            e_dot[b, 3 + j] = ref_rate[b, j] - x2[b, 3 + j]
            xdd_ref[b, 3 + j] = ref_accel[b, j]


@njit(cache=True)
def finish_batch(c, has_w, w, x1, u, ref, ref_rate, known):
    """From the controller's ``u`` (N, 6), the feed-forward ``w`` (N, 6, read only when
    ``has_w``), the measured channels, the filter's state (N, 2) and the rotors' effectiveness
    the fault-aware allocation knows (n,) (read only by it): ``(thrusts, u_virtual, ref,
    ref_rate, ref_accel)``, the rotor thrusts (N, n), the virtual inputs the observer is
    told, and the filter's next state (module docstring, step 3)."""
    n = x1.shape[0]
    thrusts = np.empty((n, rotor_count(c)))
    u_virtual = np.empty((n, 6))
    ref_out = ref.copy()
    rate_out = ref_rate.copy()
    accel_out = np.empty((n, 2))
    finish_into(c, has_w, w, x1, u, ref_out, rate_out, accel_out, thrusts, u_virtual, known)
    return thrusts, u_virtual, ref_out, rate_out, accel_out


@njit(cache=True, inline="always")
def finish_into(c, has_w, w, x1, u, ref, ref_rate, ref_accel, thrusts, u_virtual, known):
    """:func:`finish_batch` into the given arrays, the filter's state ``ref``, ``ref_rate``
    advanced in place (each element is read before it is written) and its acceleration into
    ``ref_accel``."""
    n = x1.shape[0]
    n_rotors = rotor_count(c)
    check_rows(x1, n, 6)
    check_rows(u, n, 6)
    check_rows(thrusts, n, n_rotors)
    check_rows(u_virtual, n, 6)
    if has_w:
        check_rows(w, n, 6)
    check_rows(ref, n, 2)
    check_rows(ref_rate, n, 2)
    check_rows(ref_accel, n, 2)
    fault_aware = c[ALLOCATION, FAULT_AWARE] != 0.0
    if fault_aware and known.shape[0] != n_rotors:
        raise DimensionError("the known effectiveness must be (n rotors,)")
    v = np.empty(6)  # the member's commanded virtual inputs, u - w
    tilt, omega, dt = c[SCALARS, MAX_TILT], c[SCALARS, OMEGA], c[SCALARS, DT]
    has_limit = c[SCALARS, HAS_LIMIT] != 0.0
    for b in range(n):
        for i in range(6):
            v[i] = u[b, i] - w[b, i] if has_w else u[b, i]
        thrust, phi_d, theta_d = attitude_command_at(tilt, v[0], v[1], v[2], x1[b, 5])
        inside = True
        for i in range(n_rotors):  # matvec(pinv, (U_z, tau)), clipped to the rotor limits
            total = 0.0
            total += thrust * c[PINV, i]
            for j in range(3):
                total += v[3 + j] * c[PINV + 1 + j, i]
            thrusts[b, i] = minimum(maximum(total, c[T_MIN, i]), c[T_MAX, i])
            inside = inside and c[T_MIN, i] <= total <= c[T_MAX, i]
        if fault_aware:
            allocate_at(c, known, thrust, v, inside, thrusts[b])
        for j in range(2):
            command = phi_d if j == 0 else theta_d
            limit = c[SCALARS, LIMIT + j]
            r, rd = filter_step_at(omega, has_limit, limit, dt, ref[b, j], ref_rate[b, j], command)
            ref_accel[b, j] = reference_accel_at(omega, has_limit, limit, r, rd, command)
            ref[b, j] = r
            ref_rate[b, j] = rd
        virtual_input_at(c, b, has_w, w, x1, thrusts, u_virtual[b], known)


@njit(cache=True, inline="always")
def counted_thrust(c, known, thrusts, b, i):
    """The thrust [N] the cascade counts on from rotor ``i`` of member ``b``: its command,
    times its known effectiveness ``known[i]`` with the fault-aware allocation (``known``
    None: the command)."""
    if known is None:
        return thrusts[b, i]
    return thrusts[b, i] * known[i] if c[ALLOCATION, FAULT_AWARE] != 0.0 else thrusts[b, i]


@njit(cache=True, inline="always")
def virtual_input_at(c, b, has_w, w, x1, thrusts, out, known=None):
    """Member ``b``'s virtual inputs (6,) of its ``thrusts`` row at its measured attitude
    ``x1[b]``, plus ``w[b]`` when ``has_w``: the U_z row's force along the thrust axis, and
    the torque rows; with the fault-aware allocation, of the thrusts it counts on
    (:func:`counted_thrust`: the commands times the known effectiveness ``known``)."""
    n_rotors = rotor_count(c)
    ax, ay, az = thrust_axis_at(x1[b, 3], x1[b, 4], x1[b, 5])
    u_z = 0.0  # matvec(the U_z row, thrusts)
    for i in range(n_rotors):
        u_z += counted_thrust(c, known, thrusts, b, i) * c[INPUTS, i]
    out[0] = u_z * ax
    out[1] = u_z * ay
    out[2] = u_z * az
    for k in range(3):  # matvec(torque rows, thrusts)
        total = 0.0
        for i in range(n_rotors):
            total += counted_thrust(c, known, thrusts, b, i) * c[INPUTS + 1 + k, i]
        out[3 + k] = total
    if has_w:
        for i in range(6):
            out[i] = out[i] + w[b, i]


@njit(cache=True)
def allocate_at(c, known, thrust, v, inside, out):
    """The fault-aware allocation of one member into ``out`` (n,) [N], which holds the
    least-norm commands clipped to the limits (``inside``: no limit clipped them).

    The demand ``(U_z, tau_x, tau_y, tau_z) = (thrust, v[3], v[4], v[5])`` [N, N m] is
    allocated by :func:`aero_pin.kernels.allocation.allocate_into` on the rows of the
    allocation (:data:`INPUTS`) scaled by the known effectiveness ``known`` (n,), the
    commands in the rotor limits: the thrusts the allocation counts on lie in ``known``
    times the limits. With every rotor known healthy and the least-norm commands inside the
    limits, those are its answer (docs/allocation.md) and ``out`` is kept as it is, bit for
    bit; so is it for a demand that is not finite (the loop's envelope check stops the run).
    Its work arrays are made here, on this path only."""
    n_rotors = out.shape[0]
    healthy = inside
    for i in range(n_rotors):
        healthy = healthy and known[i] == 1.0
    finite = math.isfinite(thrust)
    for j in range(3):
        finite = finite and math.isfinite(v[3 + j])
    if healthy or not finite:
        return
    m = 6 if c[ALLOCATION, LATERAL_WEIGHT] > 0.0 else 4
    rows = np.empty((m, n_rotors))
    demand = np.empty(m)
    weights = np.empty(m)
    levels = np.empty(m, dtype=np.int64)
    demand[0] = thrust
    for j in range(3):
        demand[1 + j] = v[3 + j]
    for i in range(4):
        weights[i] = c[ALLOCATION, WEIGHTS + i]
        levels[i] = int(c[LEVELS, i])
        for j in range(n_rotors):
            rows[i, j] = c[INPUTS + i, j]
    for r in range(m - 4):  # the held lateral force: the healthy least-norm commands'
        total = 0.0
        for i in range(4):
            total += c[LATERAL_MAP + r, i] * demand[i]
        demand[4 + r] = total
        weights[4 + r] = c[ALLOCATION, LATERAL_WEIGHT]
        levels[4 + r] = int(c[LEVELS, 4])
        for j in range(n_rotors):
            rows[4 + r, j] = c[LATERAL + r, j]
    allocation.allocate_into(
        rows, known, c[T_MIN, :n_rotors], c[T_MAX, :n_rotors], demand, weights, levels,
        np.zeros(n_rotors), out, np.empty((allocation.work_rows(n_rotors, m), n_rotors)),
        np.empty((2, n_rotors), dtype=np.int64),
    )  # fmt: skip


@njit(cache=True)
def cascade_batch(
    code, p, c, has_w, w, x1, x2, target, ref, ref_rate, ref_accel, f, g, gamma_hat, known
):  # fmt: skip
    """One sample with the built-in law ``code`` (parameter blocks ``p`` (N, rows, 6), input
    gains ``g`` (6,)): :func:`errors_batch`, ``law_batch``, :func:`finish_batch` (``known``:
    its effectiveness). Returns ``(thrusts, u_virtual, s, ref, ref_rate, ref_accel)``."""
    n = x1.shape[0]
    thrusts = np.empty((n, rotor_count(c)))
    u_virtual = np.empty((n, 6))
    s = np.empty((n, 6))
    ref_out = ref.copy()
    rate_out = ref_rate.copy()
    accel_out = ref_accel.copy()
    cascade_into(
        code, p, c, has_w, w, x1, x2, target, ref_out, rate_out, accel_out, f, g, gamma_hat,
        thrusts, u_virtual, s, known,
    )  # fmt: skip
    return thrusts, u_virtual, s, ref_out, rate_out, accel_out


@njit(cache=True)
def cascade_into(
    code, p, c, has_w, w, x1, x2, target, ref, ref_rate, ref_accel, f, g, gamma_hat, thrusts,
    u_virtual, s, known,
):  # fmt: skip
    """:func:`cascade_batch` into the given ``thrusts`` (N, n), ``u_virtual`` and ``s`` (N, 6), the
    filter's state ``ref``, ``ref_rate``, ``ref_accel`` (N, 2) advanced in place, with the
    known effectiveness ``known`` (n,) (read by the fault-aware allocation only)."""
    n = x1.shape[0]
    e = np.empty((n, 6))
    e_dot = np.empty((n, 6))
    xdd_ref = np.empty((n, 6))
    errors_into(x1, x2, target, ref, ref_rate, ref_accel, e, e_dot, xdd_ref)
    check_rows(f, n, 6)
    check_rows(gamma_hat, n, 6)
    check_rows(s, n, 6)
    if p.shape[0] != n or p.shape[2] != 6 or g.shape[0] != 6:
        raise DimensionError("the law's parameter blocks must be (N, rows, 6) and g (6,)")
    u = np.empty((n, 6))
    law_into(code, p, e, e_dot, xdd_ref, f, g, gamma_hat, u, s)
    finish_into(c, has_w, w, x1, u, ref, ref_rate, ref_accel, thrusts, u_virtual, known)


# -- the cascade's pieces, for its public methods ------------------------------------------


@njit(cache=True)
def attitude_command_batch(c, u_position, yaw):
    """:func:`attitude_command_at` over a batch: ``u_position`` (N, 3), ``yaw`` (N,); returns
    ``(U_z, phi_d, theta_d)``, each (N,)."""
    n = u_position.shape[0]
    thrust = np.empty(n)
    phi = np.empty(n)
    theta = np.empty(n)
    tilt = c[SCALARS, MAX_TILT]
    for b in range(n):
        thrust[b], phi[b], theta[b] = attitude_command_at(
            tilt, u_position[b, 0], u_position[b, 1], u_position[b, 2], yaw[b]
        )
    return thrust, phi, theta


@njit(cache=True)
def filter_omega_batch(c, ref, command):
    """:func:`filter_omega_at` over (N, 2) arrays."""
    out = np.empty(ref.shape)
    omega, has_limit = c[SCALARS, OMEGA], c[SCALARS, HAS_LIMIT] != 0.0
    for b in range(ref.shape[0]):
        for j in range(2):
            limit = c[SCALARS, LIMIT + j]
            out[b, j] = filter_omega_at(omega, has_limit, limit, ref[b, j], command[b, j])
    return out


@njit(cache=True)
def filter_step_batch(c, ref, ref_rate, command):
    """:func:`filter_step_at` over (N, 2) arrays: ``(ref, ref_rate)``."""
    ref_out = np.empty(ref.shape)
    rate_out = np.empty(ref.shape)
    omega, has_limit, dt = c[SCALARS, OMEGA], c[SCALARS, HAS_LIMIT] != 0.0, c[SCALARS, DT]
    for b in range(ref.shape[0]):
        for j in range(2):
            ref_out[b, j], rate_out[b, j] = filter_step_at(
                omega,
                has_limit,
                c[SCALARS, LIMIT + j],
                dt,
                ref[b, j],
                ref_rate[b, j],
                command[b, j],
            )
    return ref_out, rate_out


@njit(cache=True)
def reference_accel_batch(c, ref, ref_rate, command):
    """:func:`reference_accel_at` over (N, 2) arrays."""
    out = np.empty(ref.shape)
    omega, has_limit = c[SCALARS, OMEGA], c[SCALARS, HAS_LIMIT] != 0.0
    for b in range(ref.shape[0]):
        for j in range(2):
            out[b, j] = reference_accel_at(
                omega, has_limit, c[SCALARS, LIMIT + j], ref[b, j], ref_rate[b, j], command[b, j]
            )
    return out


@njit(cache=True)
def thrust_axis_batch(angles):
    """:func:`thrust_axis_at` over ZYX Euler angles (N, 3): the body z axes (N, 3)."""
    out = np.empty((angles.shape[0], 3))
    for b in range(angles.shape[0]):
        out[b, 0], out[b, 1], out[b, 2] = thrust_axis_at(angles[b, 0], angles[b, 1], angles[b, 2])
    return out
