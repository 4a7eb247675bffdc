"""Rotor checks: thrust axes, spins and yaw, the allocation, hover and single-rotor losses.

Wrenches are in the body frame about the airframe CoM, ordered ``[fx fy fz tx ty tz]``, as
``robot.allocation`` is. The rotor geometry is re-read from the Pinocchio model's rotor
frames (not taken from the allocation), so the checks also test the allocation itself.

Hover is the level airframe at rest with the arm at ``q_arm`` (default: all arm joints at 0,
clipped into their limits): the rotors must produce the wrench that holds the whole robot
still, ``rnea(q, 0, 0)`` on the free-flyer, moved to the airframe CoM.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from scipy.optimize import linprog

from aero_pin.robot.allocation import (
    CONTROL_ROWS,
    RANK_TOLERANCE,
    control_rank,
    length_scale_m,
)
from aero_pin.robot.loader import AerialRobot
from aero_pin.robot.static_hover import hover_wrench
from aero_pin.testing.result import CheckResult, asserting, fmt

AXIS_NAMES = ("fx", "fy", "fz", "tx", "ty", "tz")
ATTITUDE_ROWS = CONTROL_ROWS
"""Rows a multirotor must produce independently: thrust fz and the torques tx, ty, tz."""
EXACT_TOLERANCE = 1e-10
RANK_RTOL = RANK_TOLERANCE
LP_TOL = 1e-9


def _names(robot: AerialRobot) -> list[str]:
    return [r.frame for r in robot.sidecar.rotors]


def rotor_frame_wrenches(robot: AerialRobot) -> np.ndarray:
    """(6, n): unit thrust of each rotor with its reaction torque, from its Pinocchio frame,
    as a body wrench about the airframe CoM (what ``robot.allocation`` should equal)."""
    k_m = robot.sidecar.yaw_moment_coeff_m
    to_com = pin.SE3(np.eye(3), robot.airframe_com_m)
    cols = []
    for fid, spin in zip(robot.rotor_frame_ids, robot.spins, strict=True):
        local = pin.Force(np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, spin * k_m]))
        cols.append(to_com.actInv(robot.model.frames[fid].placement.act(local)).vector)
    return np.array(cols).T


def _frame_axes(robot: AerialRobot) -> np.ndarray:
    return np.array([robot.model.frames[f].placement.rotation[:, 2] for f in robot.rotor_frame_ids])


def _length_scale(robot: AerialRobot) -> float:
    return length_scale_m(robot.rotor_positions_m, robot.airframe_com_m)


def _scaled(robot: AerialRobot, matrix: np.ndarray) -> np.ndarray:
    """Torque rows divided by the rotor arm length, so that all rows are in N."""
    scale = np.array([1.0, 1.0, 1.0] + [1.0 / _length_scale(robot)] * 3)
    return matrix * (scale[:, None] if matrix.ndim == 2 else scale)


def _rank(matrix: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    u, s, _ = np.linalg.svd(matrix)
    if s.size == 0 or s[0] == 0:
        return 0, s, u[:, :0]
    r = int(np.sum(s > RANK_RTOL * s[0]))
    return r, s, u[:, :r]


# --- thrust axes and spins ---------------------------------------------------------------


def check_thrust_axes_up(robot: AerialRobot, max_tilt_deg: float = 60.0) -> CheckResult:
    """Every rotor's thrust axis points up (within ``max_tilt_deg`` of body +z) at level hover."""
    axes = _frame_axes(robot)
    tilt = np.degrees(np.arctan2(np.linalg.norm(axes[:, :2], axis=1), axes[:, 2]))
    checked = f"every thrust axis is within {fmt(max_tilt_deg)} deg of vertical (up) at level hover"
    bad = [k for k in range(len(tilt)) if tilt[k] > max_tilt_deg]
    details = {"tilt_deg": dict(zip(_names(robot), tilt.tolist(), strict=True))}
    residual = float(tilt.max())
    if bad:
        names = _names(robot)
        parts = [
            f"rotor {names[k]!r} thrust axis points "
            f"{'down' if axes[k, 2] < 0 else 'sideways'} at level hover (body z component "
            f"{axes[k, 2]:+.3f}, {fmt(tilt[k])} deg from vertical)"
            for k in bad
        ]
        return CheckResult(
            "thrust_axes_up",
            checked,
            residual,
            max_tilt_deg,
            "deg",
            False,
            "; ".join(parts) + "; the rotor frame's +z must be the thrust direction",
            tuple(names[k] for k in bad),
            details,
        )
    return CheckResult(
        "thrust_axes_up",
        checked,
        residual,
        max_tilt_deg,
        "deg",
        True,
        f"all {len(tilt)} thrust axes point up; the largest tilt is {fmt(residual)} deg",
        (),
        details,
    )


def _azimuth_neighbours(robot: AerialRobot) -> list[tuple[int, int]]:
    rel = robot.rotor_positions_m - robot.airframe_com_m
    order = list(np.argsort(np.arctan2(rel[:, 1], rel[:, 0])))
    n = len(order)
    out = [(0, 0)] * n
    for i, k in enumerate(order):
        out[k] = (order[i - 1], order[(i + 1) % n])
    return out


def check_yaw_balance(robot: AerialRobot) -> CheckResult:
    """Equal thrusts on all rotors give no yaw moment (the spins balance)."""
    yaw = rotor_frame_wrenches(robot)[5]
    residual = abs(float(yaw.sum()))
    spins = robot.spins.astype(int)
    checked = "equal thrusts on all rotors give zero yaw moment (the spins balance)"
    count = f"spins: {int(np.sum(spins > 0))} x +1, {int(np.sum(spins < 0))} x -1"
    details = {"yaw_per_rotor_m": dict(zip(_names(robot), yaw.tolist(), strict=True))}
    if residual <= EXACT_TOLERANCE:
        return CheckResult(
            "yaw_balance",
            checked,
            residual,
            EXACT_TOLERANCE,
            "N m per N",
            True,
            f"equal thrusts leave a yaw moment of {fmt(residual)} N m per N ({count})",
            (),
            details,
        )
    names = _names(robot)
    k_m = robot.sidecar.yaw_moment_coeff_m
    reversed_ = [k for k in range(len(yaw)) if spins[k] * yaw[k] <= 0]
    neighbours = _azimuth_neighbours(robot)
    if reversed_:
        culprits = [names[k] for k in reversed_]
        why = "; ".join(
            f"{names[k]} yaws the airframe against its spin {int(spins[k]):+d} (see yaw_signs)"
            for k in reversed_
        )
    else:
        lonely = [k for k, (a, b) in enumerate(neighbours) if spins[a] == spins[k] == spins[b]]
        culprits = [names[k] for k in lonely]
        why = (
            "; ".join(
                f"{names[k]} spins {int(spins[k]):+d} like both its neighbours "
                f"({names[neighbours[k][0]]}, {names[neighbours[k][1]]}): "
                "its spin is probably flipped"
                for k in lonely
            )
            or "no single rotor breaks the alternation of spins; check every spin"
        )
    message = (
        f"at equal thrusts the rotors leave a yaw moment of {fmt(yaw.sum())} N m per N of "
        f"thrust ({fmt(yaw.sum() / k_m)} k_m; {count}); {why}"
    )
    return CheckResult(
        "yaw_balance",
        checked,
        residual,
        EXACT_TOLERANCE,
        "N m per N",
        False,
        message,
        tuple(culprits) or tuple(names),
        details,
    )


def check_yaw_signs(robot: AerialRobot) -> CheckResult:
    """Each rotor's reaction torque yaws the airframe with the sign its spin says.

    spin +1 (clockwise seen from above) must give a reaction torque about body +z, spin -1
    about body -z; the torque is read from the rotor's Pinocchio frame at level hover.
    The residual is the number of rotors whose sign is wrong.
    """
    k_m = robot.sidecar.yaw_moment_coeff_m
    axes = _frame_axes(robot)
    reaction_z = robot.spins * k_m * axes[:, 2]
    names = _names(robot)
    bad = [k for k in range(len(names)) if robot.spins[k] * reaction_z[k] <= 0]
    checked = "each rotor's reaction torque about body z has the sign of its spin"
    details = {"reaction_yaw_per_n_m": dict(zip(names, reaction_z.tolist(), strict=True))}
    if bad:
        parts = [
            f"rotor {names[k]!r} (spin {int(robot.spins[k]):+d}) yaws the airframe by "
            f"{fmt(reaction_z[k])} N m per N, the opposite of its spin, because its thrust axis "
            f"has body z component {axes[k, 2]:+.3f}"
            for k in bad
        ]
        return CheckResult(
            "yaw_signs",
            checked,
            float(len(bad)),
            0.0,
            "rotors",
            False,
            "; ".join(parts),
            tuple(names[k] for k in bad),
            details,
        )
    return CheckResult(
        "yaw_signs",
        checked,
        0.0,
        0.0,
        "rotors",
        True,
        f"all {len(names)} rotors yaw the airframe with the sign of their spin",
        (),
        details,
    )


# --- the allocation --------------------------------------------------------------------


def check_allocation_rank(robot: AerialRobot) -> CheckResult:
    """The allocation produces thrust and all three torques independently (rank 4 on those
    rows); the result says which of the six wrench directions the rotors can produce."""
    A = _scaled(robot, robot.allocation)
    rank6, s6, basis = _rank(A)
    rank4 = robot.control_rank()
    produced: list[str] = []
    coupled: list[str] = []
    impossible: list[str] = []
    for i, axis in enumerate(AXIS_NAMES):
        e = np.zeros(6)
        e[i] = 1.0
        gap = float(np.linalg.norm(e - basis @ (basis.T @ e)))
        (produced if gap < 1e-9 else impossible if gap > 1 - 1e-9 else coupled).append(axis)
    desc = f"rank {rank6} of 6: it produces {', '.join(produced) or 'nothing'} independently"
    if coupled:
        desc += f"; {', '.join(coupled)} only in combination with each other"
    if impossible:
        desc += f"; it cannot produce {', '.join(impossible)}"
    checked = "the allocation produces fz, tx, ty, tz independently (rank 4 on those rows)"
    details = {
        "rank": rank6,
        "attitude_rank": rank4,
        "singular_values_scaled_n": s6.tolist(),
        "produces": produced,
        "coupled": coupled,
        "cannot_produce": impossible,
    }
    residual = float(4 - rank4)
    if rank4 < 4:
        names = _names(robot)
        weak = np.abs(np.linalg.svd(A[list(ATTITUDE_ROWS)])[2][-1])
        culprits = tuple(names[k] for k in np.flatnonzero(weak > 1e-6))
        message = (
            f"the allocation has rank {rank4} on fz, tx, ty, tz (needs 4): the rotors cannot "
            f"control thrust and all three torques independently ({desc})"
        )
        return CheckResult(
            "allocation_rank",
            checked,
            residual,
            0.0,
            "missing directions",
            False,
            message,
            culprits,
            details,
        )
    return CheckResult(
        "allocation_rank",
        checked,
        residual,
        0.0,
        "missing directions",
        True,
        f"the allocation has {desc}",
        (),
        details,
    )


def check_allocation_matches_rotor_frames(
    robot: AerialRobot, seed: int = 0, n_states: int = 5
) -> CheckResult:
    """Rotor thrusts applied as forces at the rotor frames (plus reaction torques) through ABA
    give the same motion as the allocated wrench applied at the airframe."""
    from aero_pin.testing.coupling import random_states

    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(seed)
    lo, hi = robot.thrust_limits_n
    k_m = robot.sidecar.yaw_moment_coeff_m
    at_com = pin.SE3(np.eye(3), robot.airframe_com_m)
    worst, scale = 0.0, 0.0
    for q, v, _ in random_states(robot, rng, n_states):
        T = rng.uniform(lo, hi)
        on_base = pin.Force.Zero()
        for fid, thrust, spin in zip(robot.rotor_frame_ids, T, robot.spins, strict=True):
            local = pin.Force(np.array([0, 0, thrust]), np.array([0, 0, spin * k_m * thrust]))
            on_base += model.frames[fid].placement.act(local)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        fext[1] = on_base
        tau = np.zeros(model.nv)
        a_frames = pin.aba(model, data, q, v, tau, fext).copy()
        fext[1] = at_com.act(pin.Force(robot.allocation @ T))
        a_alloc = pin.aba(model, data, q, v, tau, fext).copy()
        worst = max(worst, float(np.max(np.abs(a_frames - a_alloc))))
        scale = max(scale, float(np.max(np.abs(a_frames))))
    matrix_gap = float(np.max(np.abs(robot.allocation - rotor_frame_wrenches(robot))))
    checked = (
        "ABA with thrusts at the rotor frames equals ABA with the allocated wrench "
        f"({n_states} random states and thrusts, seed {seed})"
    )
    details = {"allocation_vs_frames_max_abs": matrix_gap, "largest_acceleration": scale}
    residual = max(worst, matrix_gap)
    passed = residual <= EXACT_TOLERANCE
    if passed:
        message = f"the allocation reproduces the rotor forces to {fmt(residual)}"
        culprits: tuple[str, ...] = ()
    else:
        cols = np.max(np.abs(robot.allocation - rotor_frame_wrenches(robot)), axis=0)
        culprits = tuple(n for n, c in zip(_names(robot), cols, strict=True) if c > 1e-10)
        message = (
            f"the allocation disagrees with the rotor frames by {fmt(residual)} "
            f"(columns of {', '.join(repr(c) for c in culprits) or 'no single rotor'})"
        )
    return CheckResult(
        "allocation_matches_rotor_frames",
        checked,
        residual,
        EXACT_TOLERANCE,
        "m/s^2, rad/s^2",
        passed,
        message,
        culprits,
        details,
    )


# --- hover and rotor losses ------------------------------------------------------------


def _equality(robot: AerialRobot, A: np.ndarray, w: np.ndarray):
    """Equations P A T = P w on the range of A (scaled), and how far w lies outside it."""
    A_s, w_s = _scaled(robot, A), _scaled(robot, w)
    _, _, basis = _rank(A_s)
    gap = float(np.linalg.norm(w_s - basis @ (basis.T @ w_s)))
    return basis.T @ A_s, basis.T @ w_s, gap / max(1.0, float(np.linalg.norm(w_s)))


def _min_utilisation(robot, A, w, lo, hi):
    """min over T >= lo of max_k (T_k - lo_k) / (hi_k - lo_k) with A T = w.

    Returns (u*, T*, binding rotor indices); u* = inf when no such T exists."""
    A_eq, b_eq, gap = _equality(robot, A, w)
    m = A.shape[1]
    if gap > 1e-9:
        return math.inf, None, []
    r = hi - lo
    A_ub = np.hstack([np.eye(m), -r[:, None]])
    res = linprog(
        np.r_[np.zeros(m), 1.0],
        A_ub=A_ub,
        b_ub=lo,
        A_eq=np.hstack([A_eq, np.zeros((A_eq.shape[0], 1))]),
        b_eq=b_eq,
        bounds=[(lo_k, None) for lo_k in lo] + [(0, None)],
        method="highs",
    )
    if res.status != 0:
        return math.inf, None, []
    binding = [k for k, mu in enumerate(res.ineqlin.marginals) if abs(mu) > LP_TOL]
    return float(res.x[-1]), res.x[:m], binding


def _max_interior(robot, A, w, lo, hi):
    """max delta with A T = w and lo + delta r <= T <= hi - delta r (r = hi - lo), delta <= 1/2.

    delta > 0: hover strictly inside the limits; delta < 0: it needs thrusts outside them;
    -inf: no thrusts at all produce the wrench."""
    A_eq, b_eq, gap = _equality(robot, A, w)
    m = A.shape[1]
    if gap > 1e-9:
        return -math.inf, None
    r = hi - lo
    A_ub = np.vstack([np.hstack([-np.eye(m), r[:, None]]), np.hstack([np.eye(m), r[:, None]])])
    res = linprog(
        np.r_[np.zeros(m), -1.0],
        A_ub=A_ub,
        b_ub=np.r_[-lo, hi],
        A_eq=np.hstack([A_eq, np.zeros((A_eq.shape[0], 1))]),
        b_eq=b_eq,
        bounds=[(None, None)] * m + [(None, 0.5)],
        method="highs",
    )
    if res.status != 0:
        return -math.inf, None
    return float(res.x[-1]), res.x[:m]


def _pinned(robot, A, w, lo, hi) -> list[tuple[int, str]]:
    """Rotors whose thrust every hover solution within the limits holds at a limit."""
    A_eq, b_eq, _ = _equality(robot, A, w)
    out = []
    for j in range(A.shape[1]):
        ends = []
        for sign in (1.0, -1.0):
            c = np.zeros(A.shape[1])
            c[j] = sign
            res = linprog(
                c, A_eq=A_eq, b_eq=b_eq, bounds=list(zip(lo, hi, strict=True)), method="highs"
            )
            ends.append(res.x[j] if res.status == 0 else math.nan)
        t_min, t_max = ends
        tol = LP_TOL * max(1.0, hi[j] - lo[j])
        if t_max <= lo[j] + tol:
            out.append((j, "thrust_min"))
        elif t_min >= hi[j] - tol:
            out.append((j, "thrust_max"))
    return out


def check_hover_within_limits(
    robot: AerialRobot, q_arm=None, min_margin: float = 0.0
) -> CheckResult:
    """Hover is reachable with every rotor within its thrust limits, with a stated margin.

    The residual is the smallest achievable load of the most loaded rotor,
    ``max_k (T_k - T_min_k) / (T_max_k - T_min_k)`` over all thrusts that hold the robot at
    hover (a linear program); the margin is one minus it. It passes when the load is at most
    ``1 - min_margin``.
    """
    A, w = robot.allocation, hover_wrench(robot, q_arm)
    lo, hi = robot.thrust_limits_n
    names = _names(robot)
    u, T, binding = _min_utilisation(robot, A, w, lo, hi)
    tol = 1.0 - min_margin
    checked = (
        "the hover wrench (level, at rest, arm at its rest pose) is reachable within every "
        f"rotor's thrust limits with a margin of at least {fmt(100 * min_margin)} % of its range"
    )
    delta, _ = _max_interior(robot, A, w, lo, hi)
    details = {
        "hover_wrench": w.tolist(),
        "weight_n": robot.total_mass_kg * robot.gravity_m_s2,
        "min_max_load": u,
        "margin": 1.0 - u,
        "thrusts_n": None if T is None else dict(zip(names, T.tolist(), strict=True)),
        "interior_margin": delta,
    }
    if T is None:
        message = (
            f"no thrusts at or above thrust_min produce the hover wrench {np.round(w, 4).tolist()}"
            " (the rotors cannot hold the robot level at rest at all)"
        )
        return CheckResult(
            "hover_within_limits",
            checked,
            math.inf,
            tol,
            "fraction of thrust range",
            False,
            message,
            tuple(names),
            details,
        )
    load = (T - lo) / (hi - lo)
    hottest = sorted(set(binding) | set(np.flatnonzero(load >= u - 1e-9).tolist()))
    k = hottest[0]
    need = (
        f"the most loaded rotor ({names[k]}, {fmt(lo[k])}-{fmt(hi[k])} N) needs "
        f"{fmt(lo[k] + u * (hi[k] - lo[k]))} N, {fmt(100 * u)} % of its range"
    )
    if u <= tol:
        message = (
            f"hover is reachable: {need}; margin {fmt(100 * (1 - u))} % "
            f"({fmt((1 - u) * (hi[k] - lo[k]))} N; required {fmt(100 * min_margin)} %)"
        )
        return CheckResult(
            "hover_within_limits",
            checked,
            u,
            tol,
            "fraction of thrust range",
            True,
            message,
            (),
            details,
        )
    culprits = tuple(names[j] for j in hottest)
    groups: dict[tuple[str, str], list[str]] = {}
    for j in hottest:
        key = (fmt(lo[j] + u * (hi[j] - lo[j])), fmt(hi[j]))
        groups.setdefault(key, []).append(names[j])
    over = ", ".join(
        f"{', '.join(group)} need{'s' if len(group) == 1 else ''} {need_n} N "
        f"{'>' if u > 1 else 'of'} thrust_max_n {max_n} N"
        for (need_n, max_n), group in groups.items()
    )
    what = "hover is out of reach" if u > 1 else "hover leaves too little margin"
    message = (
        f"{what}: at best {over} (load {fmt(100 * u)} %, allowed {fmt(100 * tol)} %); "
        f"the robot weighs {fmt(details['weight_n'])} N"
    )
    return CheckResult(
        "hover_within_limits",
        checked,
        u,
        tol,
        "fraction of thrust range",
        False,
        message,
        culprits,
        details,
    )


def check_single_rotor_loss(
    robot: AerialRobot, q_arm=None, max_fatal_losses: int | None = None
) -> CheckResult:
    """Which total losses of one rotor leave hover with full attitude control reachable.

    After rotor k stops (thrust 0), hover with full attitude control needs the other rotors
    to produce fz, tx, ty, tz independently (rank 4) and to hold hover strictly inside their
    limits, so that thrust and every torque can still move both ways. The residual is the
    number of fatal losses; by default (``max_fatal_losses=None``) the tolerance is the rotor
    count, so the check reports and does not fail: an alternating-spin hexarotor is known to
    lose full attitude control with any one rotor gone. Pass ``max_fatal_losses=0`` to
    require tolerance to every single-rotor loss.
    """
    A, w = robot.allocation, hover_wrench(robot, q_arm)
    lo, hi = robot.thrust_limits_n
    names = _names(robot)
    n = len(names)
    tol = float(n if max_fatal_losses is None else max_fatal_losses)
    per_rotor, fatal, reasons, survivors = {}, [], [], []
    for k in range(n):
        keep = [j for j in range(n) if j != k]
        Ak, lo_k, hi_k = A[:, keep], lo[keep], hi[keep]
        rank4 = control_rank(Ak, _length_scale(robot))
        delta, T = _max_interior(robot, Ak, w, lo_k, hi_k)
        ok = rank4 == 4 and delta > LP_TOL
        entry = {"attitude_rank": rank4, "interior_margin": delta, "survivable": ok}
        if ok:
            least = float(np.min(delta * (hi_k - lo_k)))
            survivors.append(f"{names[k]} (margin {fmt(100 * delta)} %, {fmt(least)} N)")
        else:
            fatal.append(names[k])
            if rank4 < 4:
                why = f"the others span only {rank4} of fz, tx, ty, tz"
            elif delta == -math.inf:
                why = "the others cannot produce the hover wrench at all"
            elif delta < -LP_TOL:
                outside = [
                    f"{names[keep[j]]} {'below' if T[j] < lo_k[j] else 'above'} its limit"
                    for j in range(len(keep))
                    if T[j] < lo_k[j] - LP_TOL or T[j] > hi_k[j] + LP_TOL
                ]
                why = f"hover needs {', '.join(outside) or 'thrusts outside the limits'}"
            else:
                pins = _pinned(robot, Ak, w, lo_k, hi_k)
                pinned = [f"{names[keep[j]]} at {limit}" for j, limit in pins]
                entry["pinned"] = pinned
                why = f"hover pins {', '.join(pinned) or 'a rotor at a limit'}"
            reasons.append(f"{names[k]}: {why}")
        per_rotor[names[k]] = entry
    details = {"per_rotor": per_rotor, "fatal": fatal}
    checked = (
        "for each rotor, whether hover with full attitude control (every remaining rotor "
        "strictly inside its limits, fz, tx, ty, tz of rank 4) survives its total loss"
    )
    if not fatal:
        summary = f"hover with full attitude control survives the loss of any one of the {n} rotors"
    elif not survivors:
        summary = f"hover with full attitude control is lost with any one of the {n} rotors gone"
    else:
        summary = (
            f"hover with full attitude control survives the loss of {len(survivors)} of the "
            f"{n} rotors, lost with any of the other {len(fatal)} gone"
        )
    if survivors:
        summary += "; survivable: " + ", ".join(survivors) + " (margin: fraction of range free)"
    if fatal:
        summary += "; fatal: " + "; ".join(reasons)
    passed = len(fatal) <= tol
    if max_fatal_losses is None:
        summary += " (reported, not required)"
    return CheckResult(
        "single_rotor_loss",
        checked,
        float(len(fatal)),
        tol,
        "fatal losses",
        passed,
        summary,
        () if passed else tuple(fatal),
        details,
    )


assert_thrust_axes_up = asserting(check_thrust_axes_up)
assert_yaw_balance = asserting(check_yaw_balance)
assert_yaw_signs = asserting(check_yaw_signs)
assert_allocation_rank = asserting(check_allocation_rank)
assert_allocation_matches_rotor_frames = asserting(check_allocation_matches_rotor_frames)
assert_hover_within_limits = asserting(check_hover_within_limits)
assert_single_rotor_loss = asserting(check_single_rotor_loss)
