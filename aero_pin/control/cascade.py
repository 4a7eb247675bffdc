"""The cascade that flies a real multirotor with the paper's channel controllers.

On a coplanar hexarotor x and y move only by tilting (docs/design.md 3.12), so on the rigid and
multibody plants one sample of control is:

1. One call of the channel controller (NFTSMC or SMC) on all six channels: the position
   channels track the set-points, the attitude channels track the filtered attitude
   references of the previous sample (one sample of delay, 1 ms at 1 kHz). It returns the
   position virtual inputs (U1, U2, U3) [N] and the body torques [N m].
2. Inversion: ``U_z = |(U1, U2, U3)|`` and, for the measured yaw psi,
   ``phi_d = asin((U1 sin psi - U2 cos psi) / U_z)``,
   ``theta_d = atan2(U1 cos psi + U2 sin psi, U3)``, both clipped to ``max_tilt_rad``.
3. A critically damped second-order filter on (phi_d, theta_d) gives the attitude references
   and their first and second derivatives for the next sample (natural frequency
   ``filter_rad_s``), integrated exactly over the sample.
4. Allocation: the least-norm rotor thrusts for (U_z, torques) through the allocation matrix,
   clipped to the rotor limits (the plant applies faults and clips again): the paper's,
   ``pinv``. Or, given the rotors' effectiveness as the flight controller knows it
   (:class:`~aero_pin.control.fault_detection.KnownEffectiveness`), the fault-aware
   allocation (docs/allocation.md): bounded least squares on the allocation scaled by that
   effectiveness, thrust, roll and pitch before yaw, inside the loop's compiled kernels
   (:func:`aero_pin.kernels.cascade.allocate_at`).

The observer is told the virtual inputs the commanded thrusts amount to at the measured
attitude (``virtual_input``), so it estimates the same lumped gamma as on the paper plant;
with the fault-aware allocation, those of the thrusts it counts on (each command times its
known effectiveness), the input the controller believes it applied: told the commands, the
observer would estimate the known loss as a disturbance that the allocation already makes up
for, and the two would compensate it twice.

How it runs. The cascade's maths is compiled, in :mod:`aero_pin.kernels.cascade` (its one
implementation), as two halves around the channel law: the errors (step 1's inputs), then
from the law's ``u`` everything after it (steps 2-4 and the observer's virtual inputs). For
the built-in laws (a controller whose class is exactly :class:`NFTSMC` or :class:`SMC`) one
compiled call does the halves and the law between them. Any other controller, a subclass of
a built-in one included (it may override ``compute``), runs in Python between the two
compiled halves, so only the inner law differs between the paths. The feed-forward stays in
Python (it may call Pinocchio): its ``w`` is computed first and handed to the kernel, which
subtracts it from ``u`` and adds it to what the observer is told, as before. The public
helpers (:func:`thrust_axis`, :meth:`CascadeLaw.attitude_command`, ``filter_omega``,
``filter_step``, ``reference_accel``) call the same compiled functions. The numpy code they
replaced is the test oracle ``tests/oracles/cascade.py``: the same numbers to 1e-12 with
numpy's AVX-512 maths, the same bits without it.

How the filter is chosen (docs/design.md 4.9). The outer loop is the position channel's
reaching law ``s_dot = -k |s|^alpha sgn(s) / Phi(s)``: with ``alpha < 1`` its local rate
``k |s|^(alpha - 1) / Phi`` grows without bound as ``s -> 0``, so any lag inside the loop
leaves a limit cycle at the amplitude where that rate meets the lag. The attitude channel
follows the filtered reference with the reference's rate and acceleration fed forward, so
the filter *is* the inner loop as the outer loop sees it. The rule: put the filter an octave
(``FILTER_SEPARATION`` = 2) above the outer loop's rate at the position tolerance
(``POSITION_TOLERANCE_M`` = 1 mm, where ``s`` is about the error),

    filter_rad_s = 2 * max over x, y, z of k e_tol^(alpha - 1) / (eta + zeta),

which for the paper's Table 2 gains is 2 x 44.9 = 89.8 rad/s, and check that the sampled
filter stays accurate (``filter_rad_s dt <= 0.2``). The limit cycle's amplitude falls about
as ``filter_rad_s^-3.8`` (measured): the inherited 12 rad/s left 48-90 mrad of pitch peak to
peak at hover, 89.8 rad/s leaves under 0.05 mrad. The paper's gains are unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from aero_pin.compiled_form import overrides
from aero_pin.control.allocation import FaultAwareAllocation
from aero_pin.control.base import Controller
from aero_pin.control.fault_detection import KnownEffectiveness
from aero_pin.control.feedforward import FeedForward
from aero_pin.control.gains import NFTSMCGains
from aero_pin.control.law import ControlLaw, has_kernel_law, inner_timings
from aero_pin.control.vehicle_model import VehicleModel
from aero_pin.exceptions import ConfigError, DimensionError
from aero_pin.kernels import cascade as kernels
from aero_pin.kernels import told_input
from aero_pin.timing import Timing, require_timing

PAPER_ROWS = [2, 3, 4, 5]


def thrust_axis(angles: np.ndarray) -> np.ndarray:
    """The body z axis in the world, ``R[:, :, 2]`` (N, 3), from ZYX Euler angles (N, 3)."""
    angles = np.asarray(angles, dtype=float)
    if angles.ndim != 2 or angles.shape[1] != 3:  # the kernel indexes unchecked
        raise DimensionError(f"angles have shape {angles.shape}; need (N, 3)")
    return kernels.thrust_axis_batch(angles)


POSITION_TOLERANCE_M = 1e-3
"""The position error the cascade is designed for [m]: its limit cycle must stay below it."""

FILTER_SEPARATION = 2.0
"""How far above the outer loop's rate the reference filter sits (an octave)."""

MAX_FILTER_DT = 0.2
"""Largest ``filter_rad_s * dt`` for which the sampled filter is accepted."""


def outer_loop_rate_rad_s(gains: NFTSMCGains, tolerance_m: float = POSITION_TOLERANCE_M) -> float:
    """The position channels' reaching-law rate at the tolerance [rad/s]:
    ``max over x, y, z of k e^(alpha - 1) / (eta + zeta)`` (Phi at s = 0 is eta + zeta)."""
    rows = slice(0, 3)
    rate = (
        gains.k[rows]
        * tolerance_m ** (gains.alpha[rows] - 1.0)
        / (gains.eta[rows] + gains.zeta[rows])
    )
    return float(np.max(rate))


def designed_filter_rad_s(
    gains: NFTSMCGains | None = None,
    tolerance_m: float = POSITION_TOLERANCE_M,
    separation: float = FILTER_SEPARATION,
) -> float:
    """The attitude-reference filter's natural frequency by the cascade's rule (module
    docstring): ``separation`` times the outer loop's rate at ``tolerance_m`` [rad/s]."""
    gains = gains or NFTSMCGains.paper_table2()
    return separation * outer_loop_rate_rad_s(gains, tolerance_m)


ATTITUDE_AUTHORITY_SHARE = 1.0
"""Share of the hover roll/pitch torque authority a large tilt command may demand at its
start (the filter's acceleration then decays as the reference closes in)."""


def tilt_accel_limit_rad_s2(
    allocation: np.ndarray,
    thrust_limits_n: tuple[np.ndarray, np.ndarray],
    input_gain: np.ndarray,
    gravity_m_s2: float,
    share: float = ATTITUDE_AUTHORITY_SHARE,
) -> np.ndarray:
    """The largest roll and pitch reference accelerations (2,) [rad/s^2] the cascade asks for.

    At hover (the least-norm thrusts for ``m g``), the largest roll (pitch) torque the
    least-norm allocation reaches before some rotor meets a thrust limit, times ``share``,
    over the nominal inertia: ``share * tau_max / I``.
    """
    pinv = np.linalg.pinv(np.asarray(allocation, dtype=float)[PAPER_ROWS])
    t_min, t_max = (np.asarray(x, dtype=float) for x in thrust_limits_n)
    mass = 1.0 / float(input_gain[2])
    hover = pinv[:, 0] * mass * gravity_m_s2
    limits = []
    for column, axis in ((1, 3), (2, 4)):  # tau_x -> roll, tau_y -> pitch
        per_nm = np.abs(pinv[:, column])
        room = np.minimum(t_max - hover, hover - t_min)
        with np.errstate(divide="ignore"):
            tau_max = float(np.min(np.where(per_nm > 0, room / per_nm, np.inf)))
        limits.append(share * max(tau_max, 0.0) * float(input_gain[axis]))
    return np.array(limits)


@dataclass(frozen=True)
class CascadeSettings:
    """Settings of the cascade that the paper does not give (chosen, stated).

    Attributes:
        filter_rad_s: natural frequency of the attitude-reference filter [rad/s]; None (the
            default) applies the rule of :func:`designed_filter_rad_s` to the controller's
            NFTSMC gains (the paper's Table 2 for a controller of another family, so that
            every controller flies the same cascade).
        max_tilt_rad: limit on the commanded roll and pitch [rad].
    """

    filter_rad_s: float | None = None
    max_tilt_rad: float = math.radians(30.0)

    def __post_init__(self) -> None:
        if self.filter_rad_s is not None and not self.filter_rad_s > 0:
            raise ConfigError(f"CascadeSettings.filter_rad_s = {self.filter_rad_s!r}; need > 0")
        if not 0 < self.max_tilt_rad < math.pi / 2:
            raise ConfigError(
                f"CascadeSettings.max_tilt_rad = {self.max_tilt_rad!r}; need 0 < tilt < pi/2"
            )


CASCADE_PARTS = ("_errors", "attitude_command", "filter_omega", "filter_step", "reference_accel")
""":class:`CascadeLaw` methods that compute parts of one sample. They are helpers, not hooks:
``__call__`` runs the compiled kernels, so a subclass overriding one is refused."""


@dataclass(frozen=True)
class CascadeState:
    """Controller state and the attitude-reference filter (value, rate) for phi and theta."""

    controller: Any
    """The controller's state, as its ``init_state`` made it."""
    ref: np.ndarray
    ref_rate: np.ndarray
    ref_accel: np.ndarray
    k: int = 0
    told: np.ndarray | None = None
    """With a vehicle model: the told-input record (:func:`aero_pin.kernels.told_input.told_into`)
    and, in ``told_u``, what the last sample told the observer (N, 6)."""
    told_u: np.ndarray | None = None


class CascadeKernel(NamedTuple):
    """A cascade's compiled form: the channel law's kernel code and packed state (N, rows,
    6), the cascade's constant block (:mod:`aero_pin.kernels.cascade`) and the reference
    filter's start (3, N, 2): value, rate, acceleration [rad, rad/s, rad/s^2], the
    told-input record's start (:func:`aero_pin.kernels.told_input.told_into`; one row of zeros
    without a vehicle model), and the rotors' effectiveness the fault-aware allocation knows
    (None for the least-norm allocation; the loop tabulates it per chunk)."""

    law_code: int
    params: np.ndarray
    constants: np.ndarray
    reference: np.ndarray
    told: np.ndarray
    known: KnownEffectiveness | None = None


class CascadeLaw(ControlLaw):
    """Position and attitude sliding-mode control, inversion, reference filter, allocation.

    Args:
        controller: the six-channel controller (its position gains fly x, y, z; its attitude
            gains fly roll, pitch, yaw).
        feedforward: subtracted from the controller's virtual inputs before the inversion
            and added back to what the observer is told (:mod:`aero_pin.control.feedforward`).
        allocation: the (6, n) allocation matrix of n rotors (thrusts -> body wrench about the
            CoM).
        thrust_limits_n: per-rotor (min, max) [N].
        timing: the run's timing (the reference filter is discretised at its ``dt_s``; the
            loop refuses to run the law at another period).
        settings: the cascade's own choices.
        vehicle: the vehicle's timing the cascade knows (:mod:`aero_pin.control.vehicle_model`),
            or None for an ideal vehicle: the observer is told the commanded thrusts.
        known_effectiveness: the rotors' effectiveness as the flight controller knows it
            (:class:`~aero_pin.control.fault_detection.KnownEffectiveness`): the cascade then
            allocates fault-aware (:class:`~aero_pin.control.allocation.FaultAwareAllocation`'s
            default levels and weights, the commands in the rotor limits); None (the
            default): the paper's least-norm allocation clipped to the limits.
    """

    def __init__(
        self,
        controller: Controller,
        allocation: np.ndarray,
        thrust_limits_n: tuple[np.ndarray, np.ndarray],
        timing: Timing,
        settings: CascadeSettings | None = None,
        input_gain: np.ndarray | None = None,
        gravity_m_s2: float | None = None,
        feedforward: FeedForward | None = None,
        vehicle: VehicleModel | None = None,
        known_effectiveness: KnownEffectiveness | None = None,
    ) -> None:
        overridden = [
            name
            for name in CASCADE_PARTS
            if getattr(type(self), name) is not getattr(CascadeLaw, name)
        ]
        if overridden:
            raise ConfigError(
                f"{type(self).__name__} overrides {', '.join(overridden)}: the cascade runs as "
                "compiled kernels that do not call these methods; override __call__ instead"
            )
        self.timing = require_timing(timing, "the cascade law")
        dt_s = self.timing.dt_s
        self.controller = controller
        self.feedforward = feedforward or FeedForward()
        self.name = f"cascade-{controller.name}"
        self.settings = settings or CascadeSettings()
        self.allocation = np.asarray(allocation, dtype=float)
        self._pinv = np.linalg.pinv(self.allocation[PAPER_ROWS])
        self._input_rows = self.allocation[list(PAPER_ROWS)].copy()
        self._t_min, self._t_max = (np.asarray(x, dtype=float) for x in thrust_limits_n)
        omega = self.settings.filter_rad_s
        if omega is None:
            gains = getattr(controller, "gains", None)
            omega = designed_filter_rad_s(gains if isinstance(gains, NFTSMCGains) else None)
        if omega * dt_s > MAX_FILTER_DT:
            raise ConfigError(
                f"the attitude-reference filter at {omega:.4g} rad/s is too fast for the control "
                f"period {dt_s:g} s (filter_rad_s * dt = {omega * dt_s:.3g} > {MAX_FILTER_DT}); "
                "raise control_rate_hz or lower filter_rad_s"
            )
        self.filter_rad_s = float(omega)
        self._omega = self.filter_rad_s
        self._dt = dt_s
        self.tilt_accel_limit_rad_s2 = None
        if input_gain is not None and gravity_m_s2 is not None:
            self.tilt_accel_limit_rad_s2 = tilt_accel_limit_rad_s2(
                self.allocation, thrust_limits_n, input_gain, gravity_m_s2
            )
        self._accel_limit = self.tilt_accel_limit_rad_s2
        self.vehicle = None if vehicle is None or vehicle.is_ideal else vehicle
        row = None
        if self.vehicle is not None:
            row = told_input.vehicle_row(
                self.vehicle.actuator_time_constant_s, self.vehicle.delay_periods(self.timing), dt_s
            )
        n = self.allocation.shape[1]
        self.known_effectiveness = known_effectiveness
        fault_aware, lateral = None, None
        if known_effectiveness is not None:
            if known_effectiveness.n_rotors != n:
                raise DimensionError(
                    f"the known effectiveness has {known_effectiveness.n_rotors} rotors; the "
                    f"allocation has {n}"
                )
            allocator = FaultAwareAllocation(
                self.allocation,
                (np.broadcast_to(self._t_min, (n,)), np.broadcast_to(self._t_max, (n,))),
            )
            fault_aware = (allocator.weights, allocator.levels.astype(float))
            if allocator.holds_lateral:
                lateral = (
                    allocator.lateral_rows,
                    allocator.lateral_map,
                    float(allocator.solved_weights[-1]),
                    int(allocator.solved_levels[-1]),
                )
        self._healthy = np.ones(n)
        """What the kernels are given as the known effectiveness with the least-norm
        allocation (they do not read it)."""
        self._constants = kernels.pack_constants(
            self._pinv,
            self._input_rows,
            self._t_min,
            self._t_max,
            self._omega,
            self._dt,
            self.settings.max_tilt_rad,
            self._accel_limit,
            row,
            fault_aware,
            lateral,
        )

    def part_timings(self) -> dict[str, Timing | None]:
        """The cascade (its filter's period), its controller and its feed-forward."""
        return {"the cascade law": self.timing} | inner_timings(self.controller, self.feedforward)

    def _errors(self, state: CascadeState, x1, x2, target):
        """``(e, e_dot, xdd_ref)`` (N, 6): the set-points' errors, roll and pitch against the
        filtered references, whose acceleration is fed forward."""
        return kernels.errors_batch(x1, x2, target, state.ref, state.ref_rate, state.ref_accel)

    def start(self, x1, x2, target) -> CascadeState:
        ref = x1[:, 3:5].copy()
        zero = np.zeros_like(ref)
        seed = CascadeState(None, ref, zero, zero)
        e, e_dot, _ = self._errors(seed, x1, x2, target)
        told = None
        if self.vehicle is not None:
            told = np.zeros((told_input.told_slots(self._constants), x1.shape[0], 6))
        return CascadeState(self.controller.init_state(e, e_dot), ref, zero, zero, told=told)

    def observer_input(self, state: CascadeState, u_virtual: np.ndarray) -> np.ndarray:
        """With a vehicle model, the modelled input the next measurement reflects (module
        :mod:`aero_pin.kernels.cascade`); else ``u_virtual``."""
        return u_virtual if state.told_u is None else state.told_u

    def kernel_form(self, state: CascadeState) -> CascadeKernel | None:
        """The compiled form from the start ``state`` (:class:`CascadeKernel`), or None when
        the controller's law has no kernel or a subclass replaces this class's sample."""
        if overrides(self, CascadeLaw, ("start", "__call__", "log_extra")):
            return None
        if not has_kernel_law(self.controller):
            return None
        reference = np.stack((state.ref, state.ref_rate, state.ref_accel))
        told = state.told if state.told is not None else np.zeros((1, state.ref.shape[0], 6))
        return CascadeKernel(
            self.controller.law_code,
            state.controller.packed,
            self._constants,
            np.ascontiguousarray(reference, dtype=float),
            np.array(told, dtype=float),
            self.known_effectiveness,
        )

    def log_extra(self, state: CascadeState, target: np.ndarray) -> dict[str, np.ndarray]:
        """``attitude_reference_rad`` (N, 3): the roll and pitch references this sample's
        attitude errors are taken against, and the yaw set-point [rad]."""
        return {"attitude_reference_rad": np.concatenate((state.ref, target[:, 5:6]), axis=1)}

    def attitude_command(self, u_position: np.ndarray, yaw: np.ndarray):
        """(U_z [N], phi_d, theta_d [rad]) from the position virtual inputs (N, 3) at the
        measured yaw (N,): ``U_z = |U|``, ``phi_d = asin((U1 sin psi - U2 cos psi) / U_z)``,
        ``theta_d = atan2(U1 cos psi + U2 sin psi, U3)``, both clipped to ``max_tilt_rad``."""
        u_position = np.asarray(u_position, dtype=float)
        if u_position.ndim != 2 or u_position.shape[1] != 3:  # the kernel indexes unchecked
            raise DimensionError(f"u_position has shape {u_position.shape}; need (N, 3)")
        yaw = np.broadcast_to(np.asarray(yaw, dtype=float), u_position.shape[:1])
        return kernels.attitude_command_batch(self._constants, u_position, yaw)

    def filter_omega(self, ref: np.ndarray, command: np.ndarray) -> np.ndarray:
        """The filter's natural frequency for this sample, per element [rad/s]: the designed
        ``filter_rad_s``, lowered for a large gap ``|command - ref|`` to
        ``sqrt(limit / gap)`` so that the filter's initial acceleration ``omega^2 gap`` stays
        within the tilt-acceleration limit (small signals see the full bandwidth)."""
        return kernels.filter_omega_batch(self._constants, *_as_pairs(ref, command))

    def filter_step(self, ref: np.ndarray, ref_rate: np.ndarray, command: np.ndarray):
        """The reference filter over one sample with ``command`` held: ``(ref, ref_rate)``.

        Critically damped at the sample's :meth:`filter_omega`, integrated exactly:
        ``r(t) = c + (A + B t) exp(-w t)`` with ``A = r0 - c``, ``B = r0' + w A``."""
        return kernels.filter_step_batch(self._constants, *_as_pairs(ref, ref_rate, command))

    def reference_accel(self, ref: np.ndarray, ref_rate: np.ndarray, command: np.ndarray):
        """The filter's acceleration at (ref, ref_rate), fed forward to the attitude channels:
        ``omega^2 (command - ref) - 2 omega ref_rate``."""
        return kernels.reference_accel_batch(self._constants, *_as_pairs(ref, ref_rate, command))

    def known_at(self, k: int) -> np.ndarray:
        """The rotors' effectiveness the allocation knows at sample ``k`` (n,) (ones with the
        least-norm allocation, which does not read it)."""
        known = self.known_effectiveness
        return self._healthy if known is None else known.at(k)

    def __call__(self, state: CascadeState, x1, x2, target, f, g, gamma_hat):
        known = self.known_at(state.k)
        if has_kernel_law(self.controller):  # else it runs between the cascade's two halves
            w = self.feedforward(state.k, x1, x2)
            thrusts, u_virtual, s, ref, ref_rate, ref_accel = kernels.cascade_batch(
                self.controller.law_code,
                state.controller.packed,
                self._constants,
                w is not None,
                x1 if w is None else w,  # not read without a feed-forward
                x1,
                x2,
                target,
                state.ref,
                state.ref_rate,
                state.ref_accel,
                f,
                g,
                gamma_hat,
                known,
            )
        else:
            e, e_dot, xdd_ref = self._errors(state, x1, x2, target)
            u, s = self.controller.compute(state.controller, e, e_dot, xdd_ref, f, g, gamma_hat)
            u = np.asarray(u, dtype=float)
            w = self.feedforward(state.k, x1, x2)
            thrusts, u_virtual, ref, ref_rate, ref_accel = kernels.finish_batch(
                self._constants,
                w is not None,
                u if w is None else w,  # not read without a feed-forward
                x1,
                u,
                state.ref,
                state.ref_rate,
                known,
            )
        told, told_u = None, None
        if state.told is not None:
            told, told_u = state.told.copy(), np.empty_like(u_virtual)
            told_input.told_into(
                self._constants, state.k, w is not None, x1 if w is None else w, x1, thrusts,
                told, told_u, known,
            )  # fmt: skip
        next_state = CascadeState(
            state.controller, ref, ref_rate, ref_accel, state.k + 1, told, told_u
        )
        return next_state, thrusts, u_virtual, s


def _as_pairs(*arrays):
    """Float arrays broadcast to a common (N, 2) shape (roll, pitch).

    Raises:
        DimensionError: they do not broadcast to (N, 2) (the kernels index unchecked).
    """
    out = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in arrays))
    if out[0].ndim != 2 or out[0].shape[1] != 2:
        raise DimensionError(f"roll and pitch arrays have shape {out[0].shape}; need (N, 2)")
    return out
