"""What the cascade knows of its vehicle, and the rule that keeps its attitude loop clear of it.

A flight controller is configured with its vehicle's actuator and sensor timing (PX4, for
one, takes the motors' time constant for its actuator model and the estimator's delays as
parameters). The cascade uses the same two numbers, docs/design.md 4.14:

1. **What the observer is told.** The observer integrates the input it is told against the
   measurement it is given. Told the commanded thrusts on a vehicle whose rotors lag, it
   reads the lag as a disturbance and feeds its estimate back through the lag: the loop that
   limit-cycles at a 40 ms motor time constant and flips at 50 ms. With a vehicle model it is
   told the thrusts the rotors are modelled to make over each period (a first-order lag from
   the command, time constants up and down, averaged over the period) ``d`` periods back, ``d``
   the sensing delay: the input the measurement reflects
   (:func:`aero_pin.kernels.told_input.told_into`).
2. **The bandwidth rule.** The attitude channels' local rate at the attitude tolerance,
   ``w_att`` (:func:`attitude_rate_rad_s`, the reading the cascade's filter rule makes of the
   position channels), must leave a phase margin to what the vehicle adds at that frequency:
   the rotor lag's ``atan(w tau)`` and the delays' ``w T``, ``T`` the sensing delay plus half
   the sensor's and half the control period (a sample and hold). A first-order loop has 90 deg
   of phase margin alone; the rule keeps :data:`PHASE_MARGIN_RAD` of it:
   ``atan(w_att tau) + w_att T <= pi/2 - margin``. When the shipped gains break it, their
   attitude channels run slower by the factor ``lambda < 1`` that meets it (the exact time
   scaling of :meth:`~aero_pin.control.gains.NFTSMCGains.time_scaled`; the position channels
   and the reference filter keep theirs), down to :data:`SMALLEST_TIME_SCALE`. A vehicle that
   needs slower, and a controller given with its own gains, are checked and a shortfall is
   reported with its numbers (:func:`margin_report`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aero_pin.control.gains import NFTSMCGains, SMCGains
from aero_pin.exceptions import ConfigError
from aero_pin.params import CHANNELS
from aero_pin.timing import Timing

ATTITUDE = tuple(CHANNELS.index(ch) for ch in ("phi", "theta", "psi"))
"""The attitude channels: the ones the rules read and time-scale."""


def attitude_scales(scale: float) -> np.ndarray:
    """Per-channel time scale (6,): ``scale`` on phi, theta, psi, 1 on x, y, z."""
    scales = np.ones(len(CHANNELS))
    scales[list(ATTITUDE)] = scale
    return scales


PHASE_MARGIN_RAD = math.radians(45.0)
"""The phase margin the rule keeps (chosen: the textbook 45 deg of a well-damped loop, whose
step overshoots by about a fifth)."""

ATTITUDE_TOLERANCE_RAD = 0.01
"""The attitude error the rule reads the loop's rate at [rad] (chosen: the 10 mrad of pitch
peak to peak a hover is held to in the motor-lag study). A terminal sliding mode's local rate
grows without bound as the error shrinks, so any lag leaves a limit cycle; the rule asks that
the one it leaves stays below this."""

SMALLEST_TIME_SCALE = 0.5
"""The slowest the rule runs the attitude channels, ``lambda`` [-] (chosen, measured: at a
150 ms rotor time constant the hover's pitch peak to peak is 4.6 mrad at lambda = 0.7, 8.5 at
0.55 and 38 at 0.39, where the attitude loop no longer sits clear of the position loop); a
vehicle that needs slower is reported."""


@dataclass(frozen=True)
class VehicleModel:
    """The vehicle timing the cascade is configured with.

    Attributes:
        rotor_time_constant_up_s: the rotors' thrust time constant speeding up [s], >= 0 (0:
            thrust as commanded).
        rotor_time_constant_down_s: slowing down [s], >= 0.
        sensing_delay_s: the measurement's transport delay [s], >= 0.
        sensing_interval_s: the time between two sensor samples [s], >= 0 (0: every control
            period).
    """

    rotor_time_constant_up_s: float = 0.0
    rotor_time_constant_down_s: float = 0.0
    sensing_delay_s: float = 0.0
    sensing_interval_s: float = 0.0

    def __post_init__(self) -> None:
        for name in (
            "rotor_time_constant_up_s",
            "rotor_time_constant_down_s",
            "sensing_delay_s",
            "sensing_interval_s",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConfigError(f"VehicleModel.{name} = {value!r} is not a number; need >= 0")
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"VehicleModel.{name} = {value!r} is not allowed: need >= 0")
            object.__setattr__(self, name, float(value))

    @classmethod
    def of(cls, holder: object) -> VehicleModel | None:
        """The model of the vehicle effects a plant or a scenario holds (its
        ``rotor_dynamics`` and ``sensing``), or None when it has neither (an ideal vehicle)."""
        rotors = getattr(holder, "rotor_dynamics", None)
        sensing = getattr(holder, "sensing", None)
        if rotors is None and sensing is None:
            return None
        up = rotors.time_constant_up_s if rotors is not None else 0.0
        down = rotors.time_constant_down_s if rotors is not None else 0.0
        delay = sensing.delay_s if sensing is not None else 0.0
        rate = getattr(sensing, "sample_rate_hz", None)
        return cls(up, down, delay, 1.0 / rate if rate else 0.0)

    @property
    def actuator_time_constant_s(self) -> float:
        """The one time constant of the cascade's actuator model [s]: the mean of the rotors'
        up and down constants (the observer's model lags each virtual input, a linear filter,
        so it cannot switch with the direction of each rotor)."""
        return 0.5 * (self.rotor_time_constant_up_s + self.rotor_time_constant_down_s)

    @property
    def is_ideal(self) -> bool:
        """Thrust as commanded and the state as it is: nothing to model."""
        return max(self.rotor_time_constant_up_s, self.rotor_time_constant_down_s) == 0 and (
            self.sensing_delay_s == 0
        )

    def delay_periods(self, timing: Timing) -> int:
        """The sensing delay in control periods (it is a whole number of them).

        Raises:
            ConfigError: it is not.
        """
        periods = self.sensing_delay_s / timing.dt_s
        whole = round(periods)
        if abs(periods - whole) > 1e-6:
            raise ConfigError(
                f"sensing delay {self.sensing_delay_s!r} s is not a whole number of control "
                f"periods ({timing.dt_s:g} s)"
            )
        return int(whole)

    def phase_lag_rad(self, omega_rad_s: float, dt_s: float) -> float:
        """What the vehicle adds to a loop's phase at ``omega_rad_s`` [rad]: the slower
        rotor time constant's ``atan(w tau)`` and ``w T`` of the delays, ``T`` = the sensing
        delay + half the sensor interval + half the control period ``dt_s`` [s]."""
        tau = max(self.rotor_time_constant_up_s, self.rotor_time_constant_down_s)
        hold = self.sensing_delay_s + 0.5 * self.sensing_interval_s + 0.5 * dt_s
        return math.atan(omega_rad_s * tau) + omega_rad_s * hold


def attitude_rate_rad_s(
    gains: object, tolerance_rad: float = ATTITUDE_TOLERANCE_RAD
) -> float | None:
    """The attitude channels' local rate at the tolerance [rad/s], the fastest of roll,
    pitch and yaw, or None for gains the rule does not know (a user's controller).

    NFTSMC: the reaching law's ``k e^(alpha - 1) / (eta + zeta)`` at ``e = tolerance_rad``
    (``Phi`` at ``s = 0`` is ``eta + zeta``; near the surface ``s`` is about the error), the
    rate the cascade's filter rule reads on the position channels. SMC: ``eps_sw / (c e) +
    k_p``, the relay's and the linear term's rate at ``s = c e``.
    """
    rows = list(ATTITUDE)
    if isinstance(gains, NFTSMCGains):
        rate = gains.k[rows] * tolerance_rad ** (gains.alpha[rows] - 1.0)
        return float(np.max(rate / (gains.eta[rows] + gains.zeta[rows])))
    if isinstance(gains, SMCGains):
        s = gains.c[rows] * tolerance_rad
        return float(np.max(gains.eps_sw[rows] / s + gains.k_p[rows]))
    return None


def phase_left_rad(vehicle: VehicleModel, omega_rad_s: float, dt_s: float) -> float:
    """The phase margin a first-order loop at ``omega_rad_s`` keeps on ``vehicle``:
    ``pi/2 - vehicle.phase_lag_rad(omega)`` [rad]."""
    return math.pi / 2 - vehicle.phase_lag_rad(omega_rad_s, dt_s)


def vehicle_time_scale(
    vehicle: VehicleModel, omega_rad_s: float, dt_s: float, margin_rad: float = PHASE_MARGIN_RAD
) -> float:
    """The largest ``lambda`` in (0, 1] for which the loop run ``lambda`` times slower keeps
    ``margin_rad`` of phase: 1 when it already does, else the root of
    ``phase_left(lambda omega) = margin`` (the lag grows with the frequency; bisection to
    1e-9). The result may be below :data:`SMALLEST_TIME_SCALE`; the caller reports that."""
    if phase_left_rad(vehicle, omega_rad_s, dt_s) >= margin_rad:
        return 1.0
    low, high = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (low + high)
        if phase_left_rad(vehicle, mid * omega_rad_s, dt_s) >= margin_rad:
            low = mid
        else:
            high = mid
    return low


@dataclass(frozen=True)
class VehicleMargin:
    """The rule's numbers for one controller on one vehicle.

    Attributes:
        attitude_rate_rad_s: the controller's attitude rate as given [rad/s].
        phase_margin_rad: the phase margin it keeps on the vehicle [rad].
        time_scale: ``lambda``, how much slower the rule runs it (1: as given) [-].
        scaled_phase_margin_rad: the margin after the rule's scaling [rad].
        required_rad: the margin the rule keeps (:data:`PHASE_MARGIN_RAD`) [rad].
    """

    attitude_rate_rad_s: float
    phase_margin_rad: float
    time_scale: float
    scaled_phase_margin_rad: float
    required_rad: float = PHASE_MARGIN_RAD

    @property
    def holds(self) -> bool:
        """Whether the loop, as it will fly, keeps the required margin."""
        return self.scaled_phase_margin_rad >= self.required_rad - 1e-9

    def as_dict(self) -> dict[str, float | bool]:
        """JSON-ready, in degrees for the phases."""
        return {
            "attitude_rate_rad_s": self.attitude_rate_rad_s,
            "phase_margin_deg": math.degrees(self.phase_margin_rad),
            "time_scale": self.time_scale,
            "scaled_phase_margin_deg": math.degrees(self.scaled_phase_margin_rad),
            "required_deg": math.degrees(self.required_rad),
            "holds": self.holds,
        }


def vehicle_margin(gains: object, vehicle: VehicleModel, dt_s: float, resize: bool):
    """The rule (module docstring) for a controller's ``gains`` on ``vehicle`` at the control
    period ``dt_s`` [s]: with ``resize``, the attitude time scale it flies at (at least
    :data:`SMALLEST_TIME_SCALE`), else 1. None for gains the rule does not know."""
    omega = attitude_rate_rad_s(gains)
    if omega is None:
        return None
    margin = phase_left_rad(vehicle, omega, dt_s)
    scale = vehicle_time_scale(vehicle, omega, dt_s) if resize else 1.0
    scale = max(scale, SMALLEST_TIME_SCALE)
    scaled = phase_left_rad(vehicle, scale * omega, dt_s)
    return VehicleMargin(omega, margin, scale, scaled)


def margin_report(margin: VehicleMargin, vehicle: VehicleModel) -> str:
    """One line on a margin the rule cannot keep, with its numbers."""
    tau = max(vehicle.rotor_time_constant_up_s, vehicle.rotor_time_constant_down_s)
    return (
        f"the attitude loop ({margin.attitude_rate_rad_s:.3g} rad/s"
        + (f", run {margin.time_scale:.3g}x" if margin.time_scale != 1.0 else "")
        + f") keeps {math.degrees(margin.scaled_phase_margin_rad):.3g} deg of phase margin "
        f"on this vehicle (rotor time constant {1e3 * tau:g} ms, sensing delay "
        f"{1e3 * vehicle.sensing_delay_s:g} ms); the cascade's rule asks for "
        f"{math.degrees(margin.required_rad):.3g} deg"
    )
