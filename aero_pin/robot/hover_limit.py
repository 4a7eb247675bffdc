"""The vehicle's physical limit: how much rotor loss a static hover with full attitude control
survives, from the rotor geometry and thrust limits alone (docs/allocation.md).

Rotor k with effectiveness ``rho_k = 1 - loss_k`` applies ``rho_k`` times its command, so its
applied thrust lies in ``[rho_k T_min_k, rho_k T_max_k]`` [N]. The hover wrench ``w`` is the
level, motionless airframe's: ``m_T g`` along body z and no torque about the airframe CoM
(``w = (0, 0, m_T g, 0, 0, 0)`` [N, N m], the allocation's order), or one the caller gives.

Which rows. ``lateral="zero"`` (the default) asks for all six rows: ``A T = w`` with the
lateral force held at zero, so tilted rotors may not leave a side force a level hover cannot
hold. The six rows are first scaled to N (torques over the longest rotor arm) and reduced to
an orthonormal basis of the range of ``A``, which drops the rows no thrust can produce (a
coplanar vehicle's fx and fy) and leaves the same solutions. ``lateral="free"`` asks only for
the four rows the cascade allocates (fz and the three torques), the hover that a vehicle which
tilts to cancel its side force would need if the tilt were free; for coplanar rotors the two
coincide.

Three answers:

(a) :func:`hover_point`: the largest margin ``delta`` (a fraction of each live rotor's own
    range, at most 1/2) with ``A T = w`` and ``rho T_min + delta rho r <= T <= rho T_max -
    delta rho r`` (``r = T_max - T_min``), a linear program (HiGHS through
    ``scipy.optimize.linprog``). A dead rotor (``rho = 0``) has ``T = 0`` and no margin to
    keep. Full attitude control needs ``delta > INTERIOR_TOLERANCE`` and the live rotors to
    move fz, tx, ty, tz independently with the lateral force held (rank 4).
(b) :func:`largest_loss`: the supremum of the common loss ``l`` of a set of rotors for which
    (a) holds, one LP in ``(T, l)`` on the closed box: the set of losses with an interior point
    is an interval (the projection of a convex set), and when the healthy vehicle has one the
    closed LP's optimum is its supremum, so the answer is exact to HiGHS's tolerance (about
    1e-9) and needs no bisection. Whether the total loss itself is survived is (a) at
    ``rho = 0``; it differs from ``l = 1`` in the supremum exactly when a rotor set must be
    pinned at a limit at total loss (the alternating-spin hexarotor).
(c) :func:`least_norm_loss`: the largest loss up to which the least-norm commands of an
    allocation that knows the effectiveness, ``c = pinv(E diag(rho)) e`` for the rows above,
    stay in ``[T_min, T_max]`` and meet the wrench: not monotone in general, so it is the first
    exit on a grid of :data:`LOSS_GRID_STEPS` steps, bisected to :data:`LOSS_TOLERANCE`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linprog

from aero_pin.arrays import real_array, real_vector
from aero_pin.exceptions import ConfigError, DimensionError
from aero_pin.robot.allocation import CONTROL_ROWS, length_scale_m, pushes_sideways
from aero_pin.robot.loader import AerialRobot, require_robot

LATERAL_MODES = ("zero", "free")
"""How the hover treats the rotors' lateral force (module docstring)."""

INTERIOR_TOLERANCE = 1e-9
"""Smallest margin (fraction of a rotor's range) that counts as strictly inside the box."""

RANK_TOLERANCE = 1e-9
"""Relative singular-value threshold of the rank and range computations."""

RESIDUAL_TOLERANCE = 1e-9
"""Largest wrench residual (scaled rows, relative to the wrench) that counts as met."""

LOSS_GRID_STEPS = 200
"""Grid steps over [0, 1] on which the least-norm bound looks for the first exit."""

LOSS_TOLERANCE = 1e-9
"""Width of the bracket the least-norm bound is bisected to [fraction of thrust]."""

LATERAL_ROWS = (0, 1)
"""The allocation rows of the lateral force (fx, fy)."""


@dataclass(frozen=True)
class HoverProblem:
    """The hover equations ``E T = e`` and the thrust box of n rotors.

    Attributes:
        equations: E (k, n), rows in N (torques divided by the longest arm).
        target: e (k,) [N].
        thrust_min_n, thrust_max_n: per-rotor limits (n,) [N].
        lateral: the rows of the lateral force as they enter E's rows (k_l, n), empty with
            ``lateral="free"``; used for the rank of full attitude control.
        control: fz, tx, ty, tz rows, scaled (4, n).
        reachable: whether the wrench lies in the range of the allocation at all.
    """

    equations: np.ndarray
    target: np.ndarray
    thrust_min_n: np.ndarray
    thrust_max_n: np.ndarray
    lateral: np.ndarray
    control: np.ndarray
    reachable: bool

    @property
    def n_rotors(self) -> int:
        """n."""
        return int(self.equations.shape[1])


@dataclass(frozen=True)
class HoverPoint:
    """Answer (a) for one effectiveness vector.

    Attributes:
        margin: the largest ``delta`` [fraction of each live rotor's range], at most 1/2;
            negative when hover needs thrusts outside the box, ``-inf`` when no thrusts
            produce the wrench.
        thrusts_n: the applied thrusts at that margin (n,) [N], or None.
        control_rank: rank of the live rotors on fz, tx, ty, tz with the lateral force held.
    """

    margin: float
    thrusts_n: np.ndarray | None
    control_rank: int

    @property
    def full_control(self) -> bool:
        """An interior hover with rank 4: thrust and every torque can move both ways."""
        return self.control_rank == 4 and self.margin > INTERIOR_TOLERANCE


@dataclass(frozen=True)
class RotorLossLimit:
    """The limits of one rotor set losing the same fraction of thrust.

    Attributes:
        rotors: 0-based rotor indices.
        largest_loss: (b), the supremum of the loss [0..1] with an interior hover; None when
            the healthy vehicle has none.
        survives_total_loss: (a) at ``rho = 0`` on these rotors.
        least_norm_loss: (c), the loss [0..1] up to which the least-norm commands stay in
            the box and meet the wrench; None when they do not at zero loss.
    """

    rotors: tuple[int, ...]
    largest_loss: float | None
    survives_total_loss: bool
    least_norm_loss: float | None

    def to_json(self, names: tuple[str, ...]) -> dict[str, Any]:
        """A JSON-able dict, rotors by name."""
        return {
            "rotors": [names[k] for k in self.rotors],
            "largest_loss": self.largest_loss,
            "survives_total_loss": self.survives_total_loss,
            "least_norm_loss": self.least_norm_loss,
        }


@dataclass(frozen=True)
class HoverLimit:
    """The vehicle's physical rotor-loss limits.

    Attributes:
        rotor_names: rotor names (the sidecar's frames), n.
        lateral: :data:`LATERAL_MODES` entry used.
        hover_wrench: w (6,) [N, N m], body frame about the airframe CoM.
        healthy_margin: (a)'s margin with every rotor healthy [fraction of range].
        single: one entry per rotor.
        pairs: one entry per pair of rotors (empty when not computed).
    """

    rotor_names: tuple[str, ...]
    lateral: str
    hover_wrench: tuple[float, ...]
    healthy_margin: float
    single: tuple[RotorLossLimit, ...]
    pairs: tuple[RotorLossLimit, ...]

    def worst_single(self) -> RotorLossLimit:
        """The single rotor whose loss is survived least (ties: the first)."""
        return min(self.single, key=lambda s: -1.0 if s.largest_loss is None else s.largest_loss)

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (losses as fractions, rotors by name)."""
        worst = self.worst_single()
        return {
            "lateral": self.lateral,
            "hover_wrench": list(self.hover_wrench),
            "healthy_margin": self.healthy_margin,
            "worst_single": worst.to_json(self.rotor_names),
            "single": [s.to_json(self.rotor_names) for s in self.single],
            "pairs": [p.to_json(self.rotor_names) for p in self.pairs],
        }


def _orthonormal_range(matrix: np.ndarray) -> np.ndarray:
    """Orthonormal basis (rows, r) of the range of ``matrix``."""
    if matrix.size == 0:
        return np.zeros((matrix.shape[0], 0))
    u, s, _ = np.linalg.svd(matrix, full_matrices=False)
    if s.size == 0 or s[0] == 0:
        return u[:, :0]
    return u[:, : int(np.sum(s > RANK_TOLERANCE * s[0]))]


def _rank(matrix: np.ndarray, scale: float) -> int:
    if matrix.size == 0:
        return 0
    s = np.linalg.svd(matrix, compute_uv=False)
    return int(np.sum(s > RANK_TOLERANCE * scale))


def hover_problem(
    allocation: object,
    thrust_min_n: object,
    thrust_max_n: object,
    wrench: object,
    length_scale: float = 1.0,
    lateral: str = "zero",
) -> HoverProblem:
    """The hover equations of an allocation (6, n), its limits (n,) [N] and a wrench (6,).

    Args:
        allocation: A (6, n), thrusts to the body wrench [fx fy fz tx ty tz].
        thrust_min_n, thrust_max_n: per-rotor limits (n,) [N], ``T_min < T_max``.
        wrench: the hover wrench (6,) [N, N m].
        length_scale: torques are divided by it [m] so every row is in N.
        lateral: ``"zero"`` or ``"free"`` (module docstring).

    Raises:
        DimensionError: shapes that disagree or no rotors.
        ConfigError: an unknown ``lateral``, limits not ordered, a length scale not > 0.
    """
    a = real_array("allocation", allocation)
    if a.ndim != 2 or a.shape[0] != 6 or a.shape[1] == 0:
        raise DimensionError(f"allocation has shape {a.shape}; need (6, n) with n >= 1 rotors")
    n = a.shape[1]
    lo = real_vector("thrust_min_n", thrust_min_n, n)
    hi = real_vector("thrust_max_n", thrust_max_n, n)
    w = real_vector("wrench", wrench, 6)
    if not np.all(hi > lo):
        raise ConfigError(f"thrust limits {lo.tolist()} .. {hi.tolist()} [N]; need min < max")
    if lateral not in LATERAL_MODES:
        raise ConfigError(f"lateral = {lateral!r}; known: {', '.join(LATERAL_MODES)}")
    if not (math.isfinite(length_scale) and length_scale > 0):
        raise ConfigError(f"length_scale = {length_scale!r} [m]; need a finite value > 0")
    scale = np.array([1.0, 1.0, 1.0] + [1.0 / length_scale] * 3)
    a_s, w_s = a * scale[:, None], w * scale
    control = a_s[list(CONTROL_ROWS)]
    if lateral == "free":
        rows, target, side = control, w_s[list(CONTROL_ROWS)], np.zeros((0, n))
    else:
        basis = _orthonormal_range(a_s)
        rows, target = basis.T @ a_s, basis.T @ w_s
        side = _orthonormal_range(a_s[list(LATERAL_ROWS)]).T @ a_s[list(LATERAL_ROWS)]
    fitted = _orthonormal_range(rows)
    gap = float(np.linalg.norm(target - fitted @ (fitted.T @ target)))
    reachable = gap <= RESIDUAL_TOLERANCE * max(1.0, float(np.linalg.norm(w_s)))
    return HoverProblem(rows, target, lo, hi, side, control, reachable)


def robot_hover_problem(
    robot: AerialRobot, lateral: str = "zero", wrench: object = None
) -> HoverProblem:
    """:func:`hover_problem` of a loaded robot; ``wrench`` defaults to the level hover
    ``(0, 0, m_T g, 0, 0, 0)`` [N, N m] (:func:`aero_pin.robot.static_hover.hover_wrench`
    gives the one that also holds the arm's static moment at a pose)."""
    require_robot(robot, "hover limit")
    lo, hi = robot.thrust_limits_n
    scale = length_scale_m(robot.rotor_positions_m, robot.airframe_com_m)
    return hover_problem(robot.allocation, lo, hi, robot_wrench(robot, wrench), scale, lateral)


def effectiveness_vector(n: int, effectiveness: object) -> np.ndarray:
    """``effectiveness`` as (n,) in [0, 1] (None: all healthy).

    Raises:
        DimensionError, ConfigError: another shape, or a value outside [0, 1].
    """
    if effectiveness is None:
        return np.ones(n)
    rho = real_vector("effectiveness", effectiveness, n)
    if np.any(rho < 0) or np.any(rho > 1):
        raise ConfigError(f"effectiveness = {rho.tolist()}; each rotor's must be in [0, 1]")
    return rho


def control_rank(problem: HoverProblem, live: np.ndarray) -> int:
    """Rank of the ``live`` rotors on fz, tx, ty, tz with the lateral force held at zero:
    ``rank([lateral; control]) - rank(lateral)`` over the live columns."""
    ctrl, side = problem.control[:, live], problem.lateral[:, live]
    scale = max(1.0, float(np.abs(problem.control).max()))
    return _rank(np.vstack([side, ctrl]), scale) - _rank(side, scale)


def hover_point(problem: HoverProblem, effectiveness: object = None) -> HoverPoint:
    """(a): the most interior hover for the given effectiveness (n,) [0..1] (module docstring).

    Raises:
        DimensionError, ConfigError: a bad effectiveness vector.
    """
    n = problem.n_rotors
    rho = effectiveness_vector(n, effectiveness)
    live = rho > 0
    rank = control_rank(problem, live)
    if not problem.reachable:
        return HoverPoint(-math.inf, None, rank)
    lo, hi = rho * problem.thrust_min_n, rho * problem.thrust_max_n
    r = hi - lo
    # variables (T, delta): maximise delta; -T + delta r <= -lo and T + delta r <= hi
    a_ub = np.vstack([np.hstack([-np.eye(n), r[:, None]]), np.hstack([np.eye(n), r[:, None]])])
    res = maximise_last(
        problem, a_ub, np.r_[-lo, hi],
        [(0.0, 0.0) if not alive else (None, None) for alive in live] + [(None, 0.5)],
    )  # fmt: skip
    if res.status != 0:
        return HoverPoint(-math.inf, None, rank)
    return HoverPoint(float(res.x[-1]), res.x[:n].copy(), rank)


def maximise_last(
    problem: HoverProblem,
    a_ub: np.ndarray | None,
    b_ub: np.ndarray | None,
    bounds: list,
    last_column: np.ndarray | None = None,
):
    """``linprog`` (HiGHS) over the thrusts T (n,) and one more variable x, maximising x,
    under ``a_ub [T; x] <= b_ub`` (None: no such rows), the hover equations
    ``E T + last_column x = e`` (default ``last_column`` 0: the equations on T alone) and
    ``bounds`` (n + 1)."""
    n, k = problem.n_rotors, problem.equations.shape[0]
    column = np.zeros((k, 1)) if last_column is None else np.reshape(last_column, (k, 1))
    return linprog(
        np.r_[np.zeros(n), -1.0],
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=np.hstack([problem.equations, column]),
        b_eq=problem.target,
        bounds=bounds,
        method="highs",
    )


def _rotor_set(n: int, rotors: object) -> tuple[int, ...]:
    try:
        indices = tuple(int(k) for k in rotors)  # type: ignore[attr-defined]
    except TypeError:
        raise ConfigError(f"rotors = {rotors!r}; need a sequence of rotor indices") from None
    if not indices:
        raise ConfigError("rotors = (); need at least one rotor index")
    bad = [k for k in indices if not 0 <= k < n]
    if bad or len(set(indices)) != len(indices):
        raise ConfigError(f"rotors = {indices}; need distinct indices in 0..{n - 1}")
    return indices


def loss_effectiveness(n: int, rotors: tuple[int, ...], loss: float) -> np.ndarray:
    """(n,) effectiveness with ``rotors`` at ``1 - loss`` and the rest healthy.

    Raises:
        ConfigError: ``loss`` outside [0, 1].
    """
    if not 0.0 <= loss <= 1.0:
        raise ConfigError(f"loss = {loss!r}; need a fraction in [0, 1]")
    rho = np.ones(n)
    rho[list(rotors)] = 1.0 - loss
    return rho


def largest_loss(problem: HoverProblem, rotors: object) -> float | None:
    """(b): the supremum of the common loss [0..1] of ``rotors`` (0-based) with an interior
    hover; None when the healthy vehicle has none (module docstring).

    Raises:
        ConfigError: an empty, repeated or out-of-range rotor set.
    """
    n = problem.n_rotors
    rotor_set = _rotor_set(n, rotors)
    if not hover_point(problem).full_control:
        return None
    lo, hi = problem.thrust_min_n, problem.thrust_max_n
    hit = np.zeros(n)
    hit[list(rotor_set)] = 1.0
    # variables (T, l): maximise l; (1 - l h_k) lo_k <= T_k <= (1 - l h_k) hi_k
    a_ub = np.vstack(
        [np.hstack([-np.eye(n), -(hit * lo)[:, None]]), np.hstack([np.eye(n), (hit * hi)[:, None]])]
    )
    res = maximise_last(problem, a_ub, np.r_[-lo, hi], [(None, None)] * n + [(0.0, 1.0)])
    if res.status != 0:  # cannot happen when the healthy LP is feasible; stated, not hidden
        raise ConfigError(f"largest_loss: the loss LP failed ({res.message})")
    return float(min(max(res.x[-1], 0.0), 1.0))


def least_norm_commands(problem: HoverProblem, effectiveness: np.ndarray) -> np.ndarray:
    """``c = pinv(E diag(rho)) e`` (n,) [N]: the least-norm commands of an allocation that
    knows the effectiveness ``rho`` (n,)."""
    return np.linalg.pinv(problem.equations * effectiveness[None, :]) @ problem.target


def least_norm_holds(problem: HoverProblem, effectiveness: np.ndarray) -> bool:
    """Whether :func:`least_norm_commands` lie in ``[T_min, T_max]`` (within 1e-9 of the
    range) and meet the hover wrench (:data:`RESIDUAL_TOLERANCE`)."""
    c = least_norm_commands(problem, effectiveness)
    lo, hi = problem.thrust_min_n, problem.thrust_max_n
    slack = INTERIOR_TOLERANCE * (hi - lo)
    residual = problem.equations @ (effectiveness * c) - problem.target
    met = float(np.linalg.norm(residual)) <= RESIDUAL_TOLERANCE * max(
        1.0, float(np.linalg.norm(problem.target))
    )
    return met and bool(np.all(c >= lo - slack) and np.all(c <= hi + slack))


def least_norm_loss(problem: HoverProblem, rotors: object) -> float | None:
    """(c): the loss [0..1] of ``rotors`` up to which the least-norm commands hold (the first
    exit on a :data:`LOSS_GRID_STEPS` grid, bisected to :data:`LOSS_TOLERANCE`); 1.0 when
    they hold at total loss, None when not even at zero loss."""
    n = problem.n_rotors
    rotor_set = _rotor_set(n, rotors)

    def holds(loss: float) -> bool:
        return least_norm_holds(problem, loss_effectiveness(n, rotor_set, loss))

    if not holds(0.0):
        return None
    grid = np.linspace(0.0, 1.0, LOSS_GRID_STEPS + 1)
    for a, b in itertools.pairwise(grid):
        if not holds(float(b)):
            lo_l, hi_l = float(a), float(b)
            while hi_l - lo_l > LOSS_TOLERANCE:
                mid = 0.5 * (lo_l + hi_l)
                lo_l, hi_l = (mid, hi_l) if holds(mid) else (lo_l, mid)
            return lo_l
    return 1.0


def rotor_loss_limit(problem: HoverProblem, rotors: object) -> RotorLossLimit:
    """(b), total loss and (c) for one rotor set."""
    rotor_set = _rotor_set(problem.n_rotors, rotors)
    dead = loss_effectiveness(problem.n_rotors, rotor_set, 1.0)
    return RotorLossLimit(
        rotor_set,
        largest_loss(problem, rotor_set),
        hover_point(problem, dead).full_control,
        least_norm_loss(problem, rotor_set),
    )


def hover_limit(
    robot: AerialRobot, lateral: str = "zero", wrench: object = None, pairs: bool = True
) -> HoverLimit:
    """The physical rotor-loss limits of ``robot``: every rotor, and every pair with ``pairs``.

    Args:
        robot: a loaded robot (any rotor count, tilted rotors).
        lateral: ``"zero"`` (all six rows) or ``"free"`` (fz and the torques only).
        wrench: the hover wrench (6,) [N, N m]; default ``(0, 0, m_T g, 0, 0, 0)``.
        pairs: also compute every pair of rotors losing the same fraction.
    """
    problem = robot_hover_problem(robot, lateral, wrench)
    n = problem.n_rotors
    single = tuple(rotor_loss_limit(problem, (k,)) for k in range(n))
    both = (
        tuple(rotor_loss_limit(problem, p) for p in itertools.combinations(range(n), 2))
        if pairs
        else ()
    )
    w = robot_wrench(robot, wrench)
    return HoverLimit(
        tuple(r.frame for r in robot.sidecar.rotors),
        lateral,
        tuple(float(x) for x in w),
        hover_point(problem).margin,
        single,
        both,
    )


def tilted_hover_limit(robot: AerialRobot, pairs: bool = False) -> HoverLimit | None:
    """:func:`hover_limit` with ``lateral = "free"`` (a hover tilted to cancel the side force,
    which a cascade that steers by tilting can use) on a vehicle whose rotors push sideways
    (:func:`~aero_pin.robot.allocation.pushes_sideways`); None on any other, where it is the level
    hover's limit."""
    scale = length_scale_m(robot.rotor_positions_m, robot.airframe_com_m)
    if not pushes_sideways(robot.allocation, scale):
        return None
    return hover_limit(robot, lateral="free", pairs=pairs)


def robot_wrench(robot: AerialRobot, wrench: object = None) -> np.ndarray:
    """The hover wrench (6,) [N, N m]: ``wrench`` or ``(0, 0, m_T g, 0, 0, 0)``."""
    if wrench is not None:
        return real_vector("wrench", wrench, 6)
    return np.array([0.0, 0.0, robot.total_mass_kg * robot.gravity_m_s2, 0.0, 0.0, 0.0])
