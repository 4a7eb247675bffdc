"""The :class:`Scenario`: a frozen description of one run.

A scenario fixes the run length and control rate, the initial state and the constant
set-points (reference velocity and acceleration are zero), the fault schedule and its
reading, the noise, the arm's lumped term and the scripted arm motion. It builds the objects
the simulation uses: :meth:`Scenario.fault_model` (``effective_input``, ``additive_accel``)
and :meth:`Scenario.disturbance` (arm term + noise). Scenarios are read from TOML by
:mod:`aero_pin.scenarios.loader`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from aero_pin.coupling.arm_motion import ARM_MOTION_FITS, LUMPED_AMPLITUDE, CycloidMotion
from aero_pin.disturbances import (
    DEFAULT_NOISE_RATE_HZ,
    BoundedUniformNoise,
    Disturbance,
    EffectivenessSchedule,
    FaultModel,
    FaultReading,
    FaultTarget,
    LumpedArmTerm,
    NoDisturbance,
    NoFault,
    SumOfDisturbances,
)
from aero_pin.disturbances.base import channel_vector
from aero_pin.exceptions import ConfigError
from aero_pin.limits import MAX_DISTANCE_M
from aero_pin.params import ChannelVehicle, VehicleParams
from aero_pin.timing import Timing
from aero_pin.vehicle.air import Aero, Wind
from aero_pin.vehicle.arm_servo import ArmServo
from aero_pin.vehicle.rotor_dynamics import RotorDynamics
from aero_pin.vehicle.sensing import Sensing

_ZERO6 = (0.0,) * 6


@dataclass(frozen=True)
class Scenario:
    """One run: timing, initial state, set-points, faults, disturbances, arm motion.

    Attributes:
        name: short identifier (``"paper-exp1"``).
        description: one line for humans.
        duration_s: run length [s], > 0.
        control_rate_hz: sampled-data control rate [Hz]; duration_s * rate must be whole.
        x0: initial position per channel [m, m, m, rad, rad, rad].
        v0: initial velocity per channel [m/s, rad/s].
        xd: constant set-point per channel (reference velocity and acceleration are 0).
        fault_schedule: effectiveness rho(t) (:class:`NoFault`: healthy).
        fault_reading: how the schedule enters (multiplicative or additive).
        fault_acts_on: what the schedule's six entries are: the paper model's channels
            (default) or the rotors (rotor k in entry k - 1).
        noise_bound: D_i of the bounded uniform noise [m/s^2, rad/s^2]; all 0: no noise.
        noise_rate_hz: noise sample-and-hold rate [Hz].
        arm_term: reading of the arm's lumped term d_tau ("paper", "torque") or None.
        arm_term_amplitude: d_tau amplitude (eq. 40: 0.18).
        arm_term_start_s, arm_term_end_s: window of d_tau [s] (eq. 40: [8, 11]).
        arm_motion: the scripted joint motion (Section 5.1), for higher-fidelity plants.
        arm_motion_fit: what an arm with another joint count than ``arm_motion`` lists gets
            (docs/design.md 2.3): ``"first-joints"`` (default; the listed joints drive its
            first joints, the others are held at 0 rad, extra listed joints are dropped) or
            ``"exact"`` (refused). See :meth:`for_arm`.
        seed: default noise seed (batch member seeds are passed to :meth:`disturbance`).
        rotor_dynamics: the vehicle plant's rotor speed lag (``[rotor_dynamics]``), or None
            for ideal rotors (every other plant ignores it).
        sensing: what the vehicle plant's controller and observer see (``[sensing]``), or
            None for the true state (every other plant ignores it).
        wind, aero: the vehicle plant's air (``[wind]``, ``[aero]``), or None for still air
            and no drag (every other plant ignores them).
        arm_servo: the vehicle plant's arm servo (``[arm_servo]``), or None for the ideal one.
        preset: the vehicle preset the scenario named (:mod:`aero_pin.vehicle.presets`;
            its tables are already in the fields above), or None.
    """

    name: str
    description: str = ""
    duration_s: float = 20.0
    control_rate_hz: float = 1000.0
    x0: tuple[float, ...] = _ZERO6
    v0: tuple[float, ...] = _ZERO6
    xd: tuple[float, ...] = _ZERO6
    fault_schedule: EffectivenessSchedule = NoFault()
    fault_reading: FaultReading = FaultReading.MULTIPLICATIVE
    fault_acts_on: FaultTarget = FaultTarget.CHANNELS
    noise_bound: tuple[float, ...] = _ZERO6
    noise_rate_hz: float = DEFAULT_NOISE_RATE_HZ
    arm_term: str | None = None
    arm_term_amplitude: float = LUMPED_AMPLITUDE
    arm_term_start_s: float = 8.0
    arm_term_end_s: float = 11.0
    arm_motion: CycloidMotion = CycloidMotion()
    seed: int = 0
    arm_motion_fit: str = "first-joints"
    rotor_dynamics: RotorDynamics | None = None
    sensing: Sensing | None = None
    wind: Wind | None = None
    aero: Aero | None = None
    arm_servo: ArmServo | None = None
    preset: str | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name):
            raise ConfigError(f"Scenario.name = {self.name!r} is not allowed: need a non-empty str")
        for key in ("duration_s", "control_rate_hz", "noise_rate_hz"):
            _require_positive(key, getattr(self, key))
        steps = self.duration_s * self.control_rate_hz
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
            raise ConfigError(
                f"Scenario duration_s * control_rate_hz = {steps!r} is not allowed: it must "
                "be a whole number of control steps"
            )
        for key in ("x0", "v0", "xd"):
            object.__setattr__(self, key, channel_vector(getattr(self, key), f"Scenario.{key}"))
        distance_m = float(np.linalg.norm(np.subtract(self.xd[:3], self.x0[:3])))
        if distance_m > MAX_DISTANCE_M:
            raise ConfigError(
                f"Scenario target is {distance_m:.6g} m from the initial position; the limit is "
                f"{MAX_DISTANCE_M:g} m (a set-point, not a journey)"
            )
        bound = channel_vector(self.noise_bound, "Scenario.noise_bound", low=0.0)
        object.__setattr__(self, "noise_bound", bound)
        object.__setattr__(self, "fault_reading", FaultReading.parse(self.fault_reading))
        object.__setattr__(self, "fault_acts_on", FaultTarget.parse(self.fault_acts_on))
        if not isinstance(self.fault_schedule, EffectivenessSchedule):
            raise ConfigError(
                f"Scenario.fault_schedule = {self.fault_schedule!r} is not an EffectivenessSchedule"
            )
        if not isinstance(self.arm_motion, CycloidMotion):
            raise ConfigError(f"Scenario.arm_motion = {self.arm_motion!r} is not a CycloidMotion")
        if self.arm_motion_fit not in ARM_MOTION_FITS:
            raise ConfigError(
                f"Scenario.arm_motion_fit = {self.arm_motion_fit!r} is not known; valid: "
                + ", ".join(repr(f) for f in ARM_MOTION_FITS)
            )
        self.lumped_arm_term()  # validates the reading, amplitude and window
        if self.rotor_dynamics is not None and not isinstance(self.rotor_dynamics, RotorDynamics):
            raise ConfigError(
                f"Scenario.rotor_dynamics = {self.rotor_dynamics!r} is not a RotorDynamics"
            )
        if self.sensing is not None:
            if not isinstance(self.sensing, Sensing):
                raise ConfigError(f"Scenario.sensing = {self.sensing!r} is not a Sensing")
            self.sensing.steps(self.timing)  # the delay and rate fit the run
        if self.wind is not None:
            if not isinstance(self.wind, Wind):
                raise ConfigError(f"Scenario.wind = {self.wind!r} is not a Wind")
            self.wind.check_run(self.duration_s)
        if self.arm_servo is not None and not isinstance(self.arm_servo, ArmServo):
            raise ConfigError(f"Scenario.arm_servo = {self.arm_servo!r} is not an ArmServo")
        if self.aero is not None:
            if not isinstance(self.aero, Aero):
                raise ConfigError(f"Scenario.aero = {self.aero!r} is not an Aero")
            self.aero.check_start(float(self.x0[2]))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"Scenario.seed = {self.seed!r} is not allowed: need an int >= 0")

    @property
    def timing(self) -> Timing:
        """Run length and control period (the one place the step count is derived)."""
        return Timing.from_rate(self.duration_s, self.control_rate_hz)

    @property
    def dt_s(self) -> float:
        """Control period [s]."""
        return self.timing.dt_s

    @property
    def n_steps(self) -> int:
        """Number of control steps in the run."""
        return self.timing.n_steps

    def for_arm(self, n_joints: int, robot: str = "the robot") -> Scenario:
        """This scenario with its arm motion resolved to an arm of ``n_joints`` joints.

        ``self`` when the motion already drives ``n_joints``; otherwise, with
        ``arm_motion_fit = "first-joints"``, a copy whose motion is
        :meth:`CycloidMotion.for_joints` (a run spec stores that resolved motion).

        Raises:
            ConfigError: ``arm_motion_fit = "exact"`` and the counts differ (naming both and
                ``robot``).
        """
        if self.arm_motion.n_joints == n_joints:
            return self
        if self.arm_motion_fit == "exact":
            raise ConfigError(
                f"scenario {self.name!r} scripts {self.arm_motion.n_joints} arm joints with "
                f'[arm_motion] fit = "exact", but {robot} has {n_joints}; give {n_joints} '
                'angles in q0 and qf, or fit = "first-joints"'
            )
        return dataclasses.replace(self, arm_motion=self.arm_motion.for_joints(n_joints))

    def initial_state(self, n: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Initial positions and velocities of a batch of ``n``, each ``(n, 6)``."""
        return np.tile(self.x0, (n, 1)), np.tile(self.v0, (n, 1))

    def target(self, n: int = 1) -> np.ndarray:
        """The constant set-points x_d of a batch of ``n``, ``(n, 6)``."""
        return np.tile(self.xd, (n, 1))

    def effectiveness(self) -> EffectivenessSchedule:
        """The fault schedule rho(t)."""
        return self.fault_schedule

    def fault_model(self) -> FaultModel:
        """The schedule with its reading, for ``effective_input`` and ``additive_accel``."""
        return FaultModel(self.fault_schedule, self.fault_reading, self.fault_acts_on)

    def noise(self, seeds: int | Sequence[int] | None = None) -> Disturbance:
        """Bounded uniform noise, one batch member per seed (default: ``(self.seed,)``)."""
        if not any(self.noise_bound):
            return NoDisturbance()
        seeds = self.seed if seeds is None else seeds
        return BoundedUniformNoise(self.noise_bound, self.noise_rate_hz, seeds, self.duration_s)

    def lumped_arm_term(self, vehicle: ChannelVehicle | None = None) -> LumpedArmTerm | None:
        """The arm's lumped pitch term (Iyy from ``vehicle``, default Table 1), or None when
        the scenario has none."""
        if self.arm_term is None:
            return None
        return LumpedArmTerm(
            self.arm_term,
            (vehicle or VehicleParams()).inertia_kg_m2[1],
            self.arm_term_amplitude,
            self.arm_term_start_s,
            self.arm_term_end_s,
        )

    def arm_term_disturbance(self, vehicle: ChannelVehicle | None = None) -> Disturbance:
        """The arm's lumped pitch term (Iyy from ``vehicle``, default Table 1) or nothing."""
        term = self.lumped_arm_term(vehicle)
        return NoDisturbance() if term is None else term

    def disturbance(
        self, seeds: int | Sequence[int] | None = None, vehicle: ChannelVehicle | None = None
    ) -> Disturbance:
        """The external disturbances d(t) + d_tau (arm term + noise), shape ``(N, 6)``.

        Not the fault: the plant adds ``fault_model().additive_accel(t)`` separately.
        """
        return SumOfDisturbances((self.arm_term_disturbance(vehicle), self.noise(seeds)))


def _require_positive(key: str, value: object) -> None:
    if isinstance(value, bool) or not (
        isinstance(value, int | float) and math.isfinite(value) and value > 0
    ):
        raise ConfigError(f"Scenario.{key} = {value!r} is not allowed: it must be > 0")
