"""Fault-aware allocation: rotor commands in their limits, by priority, knowing each rotor's
effectiveness (docs/allocation.md; the compiled solver is :mod:`aero_pin.kernels.allocation`).

For a demand ``v = (U_z, tau_x, tau_y, tau_z)`` [N, N m] and effectiveness ``rho`` (n,), the
commands ``c`` (n,) [N] lie in ``[t_min, t_max]`` and, with ``B = A4 diag(rho)``:

- when ``v`` is reachable, ``B c = v`` exactly and ``c`` is the reachable command nearest the
  preferred one (default 0: the least-norm commands, which with every rotor healthy and no
  limit reached are the pseudo-inverse's, as the cascade's ``pinv`` allocation);
- when it is not, thrust, roll and pitch come first and yaw last, lexicographically: level 0
  (U_z, tau_x, tau_y, weighted 1 per N and 1 per (N m / L), L the longest rotor arm, so a
  torque counts as the force at that arm) is met as closely as the box allows, then yaw as
  closely as it allows without giving up any of level 0. This is the order of PX4's
  sequential-desaturation allocator (``ControlAllocationSequentialDesaturation``,
  ``mixAirmodeDisabled``: roll, pitch and thrust mixed first, yaw added last and the only
  axis reduced when it saturates), solved here as a least-squares problem instead of by
  scaling.

A vehicle whose rotors can also push sideways on their own (tilted rotors: the allocation has
rank 6) makes a lateral force with every command, which the cascade, steering by tilt, does not
ask for. Redistributing thrust after a loss changes it: on the hextilt a 50 % loss of one
rotor moves it by up to 3 N (a sixth of the weight) against 1 N with the fault-blind
commands. With ``lateral = "hold"`` (the default ``"auto"`` on such a vehicle) the lateral
force ``(fx, fy)`` is two more rows, held at what the healthy vehicle's least-norm commands
make for the same demand (``A_xy pinv(A4) v``, so a healthy vehicle gets its least-norm
commands still), at the lowest priority: after yaw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aero_pin.arrays import real_array, real_vector
from aero_pin.exceptions import ConfigError, DimensionError
from aero_pin.kernels import allocation as kernels
from aero_pin.robot.allocation import PAPER_ROWS, pushes_sideways

ALLOCATIONS = ("pinv", "fault-aware")
"""The cascade's allocations (a run's ``allocation``): ``pinv``, the paper's least-norm
pseudo-inverse clipped to the rotor limits, blind to faults; ``fault-aware``, this module's,
with the rotors' effectiveness as the flight controller knows it
(:mod:`aero_pin.control.fault_detection`)."""


def check_allocation(name: object) -> str:
    """``name`` if it is one of :data:`ALLOCATIONS`.

    Raises:
        ConfigError: it is not (the message lists them).
    """
    if not (isinstance(name, str) and name in ALLOCATIONS):
        raise ConfigError(f"allocation = {name!r}; allowed: {', '.join(ALLOCATIONS)}")
    return name


DEFAULT_LEVELS = (0, 0, 0, 1)
"""Priority level of U_z, tau_x, tau_y, tau_z: thrust, roll and pitch first, yaw last."""

LATERAL_MODES = ("auto", "free", "hold")
"""What the allocation does with the lateral force (module docstring): ``free`` leaves it,
``hold`` holds it at the healthy least-norm commands' (needs an allocation of rank 6:
:func:`aero_pin.robot.allocation.pushes_sideways`), ``auto`` holds it when the allocation has
rank 6."""

LATERAL_ROWS = (0, 1)
"""The allocation rows of the lateral force (fx, fy)."""


def holds_lateral(allocation: np.ndarray, lateral: str = "auto") -> bool:
    """Whether the fault-aware allocation of ``allocation`` (6, n) holds the lateral force
    (:data:`LATERAL_MODES`).

    Raises:
        ConfigError: an unknown mode, or ``"hold"`` on a vehicle that cannot hold it.
    """
    if lateral not in LATERAL_MODES:
        raise ConfigError(f"lateral = {lateral!r}; allowed: {', '.join(LATERAL_MODES)}")
    scale = max(float(np.abs(allocation[list(PAPER_ROWS[1:])]).max()), 1e-300)
    full = pushes_sideways(allocation, scale)
    if lateral == "hold" and not full:
        raise ConfigError(
            "lateral = 'hold': this vehicle's rotors cannot push sideways on their own "
            "(the allocation's rank is below 6); use 'free' or 'auto'"
        )
    return full if lateral == "auto" else lateral == "hold"


MAX_ROTORS = 12
"""The active-set solver is meant for small n (its cost grows as n^3 per iteration)."""


@dataclass(frozen=True)
class AllocationResult:
    """One allocation.

    Attributes:
        thrusts_n: the commands (n,) [N], inside the limits.
        achieved: ``B c``: (U_z, tau_x, tau_y, tau_z) the commands produce (4,) [N, N m].
        lateral_n: the lateral force (fx, fy) they produce (2,) [N].
        converged: every stage of the solver converged (else ``thrusts_n`` is still inside
            the box and keeps what the earlier stages achieved).
    """

    thrusts_n: np.ndarray
    achieved: np.ndarray
    lateral_n: np.ndarray
    converged: bool


class FaultAwareAllocation:
    """Constrained least-squares allocation of a (6, n) allocation matrix's thrust and torque
    rows (module docstring).

    Args:
        allocation: A (6, n), thrusts [N] to the body wrench [N, N m]; ``4 <= n <= 12``.
        thrust_limits_n: per-rotor (min, max) commands (n,) each [N], ``min < max``.
        length_scale_m: L [m] of the default weights (the longest rotor arm); default: the
            largest roll/pitch torque per N of any rotor.
        levels: priority level of (U_z, tau_x, tau_y, tau_z), non-negative integers, lower
            first.
        weights: per-row weights inside a level (4,); default ``(1, 1/L, 1/L, 1/L)``.
        preferred_n: the commands to stay nearest when the demand is reachable (n,) [N];
            default 0 (least norm).
        lateral: :data:`LATERAL_MODES` (module docstring); ``"auto"`` holds the lateral
            force on a vehicle that can, at the level after the last of ``levels``, weight
            1 per N.

    Raises:
        DimensionError: shapes that disagree, or n outside 4..12.
        ConfigError: limits not ordered, weights not > 0, levels not integers >= 0.
    """

    def __init__(
        self,
        allocation: object,
        thrust_limits_n: tuple[object, object],
        length_scale_m: float | None = None,
        levels: tuple[int, ...] = DEFAULT_LEVELS,
        weights: object = None,
        preferred_n: object = None,
        lateral: str = "auto",
    ) -> None:
        a = real_array("allocation", allocation)
        if a.ndim != 2 or a.shape[0] != 6 or not 4 <= a.shape[1] <= MAX_ROTORS:
            raise DimensionError(
                f"allocation has shape {a.shape}; need (6, n) with 4 <= n <= {MAX_ROTORS}"
            )
        n = a.shape[1]
        self.rows = np.ascontiguousarray(a[list(PAPER_ROWS)])
        self.t_min = real_vector("thrust_limits_n[0]", thrust_limits_n[0], n)
        self.t_max = real_vector("thrust_limits_n[1]", thrust_limits_n[1], n)
        if not np.all(self.t_max > self.t_min):
            raise ConfigError(
                f"thrust limits {self.t_min.tolist()} .. {self.t_max.tolist()} [N]; need min < max"
            )
        if length_scale_m is None:
            length_scale_m = float(np.abs(self.rows[1:3]).max()) or 1.0
        if not (np.isfinite(length_scale_m) and length_scale_m > 0):
            raise ConfigError(f"length_scale_m = {length_scale_m!r}; need a finite value > 0")
        if len(levels) != 4 or any(not isinstance(x, int) or x < 0 for x in levels):
            raise ConfigError(
                f"levels = {levels!r}; need 4 integers >= 0 (U_z, tau_x, tau_y, tau_z)"
            )
        self.levels = np.array(levels, dtype=np.int64)
        default = [1.0] + [1.0 / length_scale_m] * 3
        self.weights = real_vector("weights", default if weights is None else weights, 4)
        if not np.all(self.weights > 0):
            raise ConfigError(f"weights = {self.weights.tolist()}; need 4 values > 0")
        self.preferred = (
            np.zeros(n) if preferred_n is None else real_vector("preferred_n", preferred_n, n)
        )
        self.lateral_rows = np.ascontiguousarray(a[list(LATERAL_ROWS)])
        self.holds_lateral = holds_lateral(a, lateral)
        self.lateral_map = self.lateral_rows @ np.linalg.pinv(self.rows)
        """(2, 4): the lateral force of the healthy least-norm commands per demand."""
        if self.holds_lateral:
            self.solved_rows = np.ascontiguousarray(np.vstack([self.rows, self.lateral_rows]))
            self.solved_levels = np.r_[self.levels, [self.levels.max() + 1] * 2]
            self.solved_weights = np.r_[self.weights, 1.0, 1.0]
        else:
            self.solved_rows, self.solved_levels = self.rows, self.levels
            self.solved_weights = self.weights

    @property
    def n_rotors(self) -> int:
        """n."""
        return int(self.rows.shape[1])

    def _effectiveness(self, effectiveness: object, shape: tuple[int, ...]) -> np.ndarray:
        if effectiveness is None:
            return np.ones(shape)
        rho = real_array("effectiveness", effectiveness)
        if rho.shape != shape:
            raise DimensionError(f"effectiveness has shape {rho.shape}; need {shape}")
        if not np.all(np.isfinite(rho)) or np.any(rho < 0) or np.any(rho > 1):
            raise ConfigError(f"effectiveness = {rho.tolist()}; each rotor's must be in [0, 1]")
        return np.ascontiguousarray(rho)

    def targets(self, demand: np.ndarray) -> np.ndarray:
        """The solved rows' targets (N, 4 or 6) for demands (N, 4) [N, N m]: the demands,
        then, when the lateral force is held, the healthy least-norm commands' [N]."""
        if not self.holds_lateral:
            return np.ascontiguousarray(demand)
        return np.ascontiguousarray(np.hstack([demand, demand @ self.lateral_map.T]))

    def _solve(self, demand: np.ndarray, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return kernels.allocate_batch(
            self.solved_rows, rho, self.t_min, self.t_max, self.targets(demand),
            self.solved_weights, self.solved_levels, self.preferred,
        )  # fmt: skip

    def __call__(self, demand: object, effectiveness: object = None) -> AllocationResult:
        """Commands for one demand (U_z, tau_x, tau_y, tau_z) (4,) [N, N m] and the rotors'
        effectiveness (n,) [0..1] (default: all healthy)."""
        v = real_vector("demand", demand, 4)
        rho = self._effectiveness(effectiveness, (self.n_rotors,))
        out, status = self._solve(v[None, :], rho[None, :])
        achieved = (self.rows * rho[None, :]) @ out[0]
        lateral = (self.lateral_rows * rho[None, :]) @ out[0]
        return AllocationResult(out[0], achieved, lateral, bool(status[0] == kernels.STATUS_OK))

    def batch(self, demand: object, effectiveness: object = None) -> np.ndarray:
        """Commands (N, n) [N] for demands (N, 4) and effectiveness (N, n) (default healthy)."""
        v = real_array("demand", demand)
        if v.ndim != 2 or v.shape[1] != 4 or not np.all(np.isfinite(v)):
            raise DimensionError(f"demand has shape {v.shape}; need (N, 4) finite values")
        rho = self._effectiveness(effectiveness, (v.shape[0], self.n_rotors))
        return self._solve(v, rho)[0]
