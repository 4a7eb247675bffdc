"""The ``vehicle`` plant: the multibody plant plus the real vehicle's effects.

The top rung of the fidelity ladder. It is :class:`~aero_pin.plants.multibody.MultibodyPlant`
with the effects a scenario switches on, each in the compiled period (one kernel branch each):

* rotor dynamics (``[rotor_dynamics]``, :mod:`aero_pin.vehicle.rotor_dynamics`): each rotor's
  speed lags its command; the state then carries the rotor speeds.

With every effect off the run is the multibody plant's, bit for bit (tested).

State: ``(Q, V, W)``, the multibody configuration and velocity and the rotor speeds W (N, n)
[rad/s] (zeros without rotor dynamics). The rotors start at the speeds of the least-norm
static hover thrusts of the whole robot (``m g`` on the thrust row, zero torques), so a
vehicle that starts in hover starts without an actuator transient.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from aero_pin.coupling.arm_motion import CycloidMotion
from aero_pin.disturbances import Disturbance, FaultModel
from aero_pin.params import ChannelVehicle
from aero_pin.plants.loop_model import read_only
from aero_pin.plants.multibody import DEFAULT_SERVO_BANDWIDTH_RAD_S, MultibodyPlant
from aero_pin.robot.loader import AerialRobot
from aero_pin.vehicle.rotor_dynamics import RotorDynamics


class VehiclePlant(MultibodyPlant):
    """``vehicle``: the multibody plant with the effects of a real vehicle.

    Args:
        robot, params, fault, noise, arm_motion, dt_s, duration_s, servo_bandwidth_rad_s:
            as :class:`~aero_pin.plants.multibody.MultibodyPlant`.
        rotor_dynamics: the rotors' speed lag, or None for ideal rotors (thrust as
            commanded).
    """

    name = "vehicle"

    def __init__(
        self,
        robot: AerialRobot,
        params: ChannelVehicle | None = None,
        fault: FaultModel | None = None,
        noise: Disturbance | None = None,
        arm_motion: CycloidMotion | None = None,
        dt_s: float = 1e-3,
        duration_s: float = 20.0,
        servo_bandwidth_rad_s: float = DEFAULT_SERVO_BANDWIDTH_RAD_S,
        rotor_dynamics: RotorDynamics | None = None,
    ) -> None:
        super().__init__(
            robot, params, fault, noise, arm_motion, dt_s, duration_s, servo_bandwidth_rad_s
        )
        self.rotor_dynamics = rotor_dynamics

    def hover_rotor_speeds(self) -> np.ndarray:
        """The rotor speeds (n,) [rad/s] of the least-norm static hover thrusts (``m g`` on
        the thrust row of the allocation, zero torques), within the limits; zeros without
        rotor dynamics."""
        if self.rotor_dynamics is None:
            return np.zeros(self.n_rotors)
        robot = self.robot
        weight = np.array([robot.total_mass_kg * robot.gravity_m_s2, 0.0, 0.0, 0.0])
        thrust = np.linalg.pinv(robot.allocation[2:6]) @ weight
        t_min, t_max = robot.thrust_limits_n
        thrust = np.clip(thrust, t_min, t_max)
        return self.rotor_dynamics.hover_speeds(thrust, t_max)

    def initial_state(self, x1: np.ndarray, x2: np.ndarray):
        """``(Q, V, W)``: the multibody state and the rotors at their hover speeds."""
        Q, V = super().initial_state(x1, x2)
        return Q, V, np.tile(self.hover_rotor_speeds(), (Q.shape[0], 1))

    def _model_fields(self) -> dict[str, Any]:
        fields = super()._model_fields()
        lag = self.rotor_dynamics
        if lag is None:
            return fields
        t_max = self.robot.thrust_limits_n[1]
        n = self.n_rotors
        return {
            **fields,
            "rotor_lag": True,
            "rotor_tau_up_s": float(lag.time_constant_up_s),
            "rotor_tau_down_s": float(lag.time_constant_down_s),
            "rotor_slew_rad_s2": float(lag.slew_rad_s2 or 0.0),
            "rotor_thrust_coeff": read_only(lag.thrust_coeffs(t_max)),
            "rotor_speed_min_rad_s": read_only(np.full(n, lag.speed_min_rad_s)),
            "rotor_speed_max_rad_s": read_only(np.full(n, lag.speed_max_rad_s)),
        }
