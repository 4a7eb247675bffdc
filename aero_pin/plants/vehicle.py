"""The ``vehicle`` plant: the multibody plant plus the real vehicle's effects.

The top rung of the fidelity ladder. It is :class:`~aero_pin.plants.multibody.MultibodyPlant`
with the effects a scenario switches on, each in the compiled period (one kernel branch each):

* rotor dynamics (``[rotor_dynamics]``, :mod:`aero_pin.vehicle.rotor_dynamics`): each rotor's
  speed lags its command; the state then carries the rotor speeds;
* sensing (``[sensing]``, :mod:`aero_pin.vehicle.sensing`): the controller and the observer
  see the state delayed, sampled, noisy and with a walking gyro bias (the log's ``x`` and
  ``v`` stay the truth, ``measured_channels`` is what they saw);
* air (``[wind]``, ``[aero]``, :mod:`aero_pin.vehicle.air`): a mean wind, a 1 - cos gust and
  Dryden turbulence (one field per member), and the body's and the rotors' drag in it and the
  ground effect under the rotors;
* the arm servo (``[arm_servo]``, :mod:`aero_pin.vehicle.arm_servo`): its bandwidth, damping
  and torque limit.

With every effect off the run is the multibody plant's, bit for bit (tested).

State: ``(Q, V, W)``, the multibody configuration and velocity and the rotor speeds W (N, n)
[rad/s] (zeros without rotor dynamics). The rotors start at the speeds of the least-norm
static hover thrusts of the whole robot (``m g`` on the thrust row, zero torques), so a
vehicle that starts in hover starts without an actuator transient.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from aero_pin.exceptions import ConfigError
from aero_pin.kernels.air import body_to_world
from aero_pin.params import ChannelVehicle
from aero_pin.plants.loop_model import read_only
from aero_pin.plants.multibody import MultibodyPlant
from aero_pin.plants.time_table import StageTable
from aero_pin.robot.loader import AerialRobot
from aero_pin.vehicle.air import Aero, Wind
from aero_pin.vehicle.arm_servo import ArmServo
from aero_pin.vehicle.rotor_dynamics import DEFAULT_SPEED_MAX_RAD_S, RotorDynamics
from aero_pin.vehicle.sensing import Sensing, SensorNoise


class VehiclePlant(MultibodyPlant):
    """``vehicle``: the multibody plant with the effects of a real vehicle.

    Args:
        robot, params: as :class:`~aero_pin.plants.multibody.MultibodyPlant`.
        rotor_dynamics: the rotors' speed lag, or None for ideal rotors (thrust as
            commanded).
        sensing: what the controller and observer see, or None for the true state.
        wind: the wind field, or None for still air.
        arm_servo: the arm servo's bandwidth, damping and torque limit, or None for the
            multibody plant's ideal servo.
        aero: the body's drag, or None for none (the wind then acts on nothing).
        sensor_seeds: one seed per batch member for the sensor's noise and the turbulence
            (default: 0, for a single member).
        **options: the multibody plant's other options (``fault``, ``noise``,
            ``arm_motion``, ``dt_s``, ``duration_s``, ``servo_bandwidth_rad_s``).

    Raises:
        ConfigError: the sensing does not fit the run's timing
            (:meth:`aero_pin.vehicle.sensing.Sensing.steps`), or the ground effect is asked
            for and a rotor of the sidecar has no ``radius_m``.
    """

    name = "vehicle"

    def __init__(
        self,
        robot: AerialRobot,
        params: ChannelVehicle | None = None,
        *,
        rotor_dynamics: RotorDynamics | None = None,
        sensing: Sensing | None = None,
        sensor_seeds: Sequence[int] = (0,),
        wind: Wind | None = None,
        aero: Aero | None = None,
        arm_servo: ArmServo | None = None,
        **options: Any,
    ) -> None:
        if arm_servo is not None:
            options |= {
                "servo_bandwidth_rad_s": arm_servo.bandwidth_rad_s,
                "servo_damping": arm_servo.damping,
            }
        super().__init__(robot, params, **options)
        self.arm_servo = arm_servo
        self.rotor_dynamics = rotor_dynamics
        self.sensing = sensing
        self._sensor_steps = (0, 1) if sensing is None else sensing.steps(self.timing)
        self.wind, self.aero = wind, aero
        self._wind = None
        if wind is not None:
            wind.check_run(self.timing.duration_s)
            velocity = wind.stage_velocity(sensor_seeds, self.dt_s)
            self._wind = StageTable(velocity, self.dt_s, self.timing.n_steps)
        if aero is not None and aero.ground_effect:
            missing = [r.frame for r in robot.sidecar.rotors if r.radius_m is None]
            if missing:
                raise ConfigError(
                    f"[aero] ground_height_m needs each rotor's radius_m in the rotor sidecar; "
                    f"robot {robot.name!r} gives none for {', '.join(missing)}"
                )
        self._sensor: SensorNoise | None = None
        if sensing is not None and sensing.noisy:
            self._sensor = SensorNoise(sensing, sensor_seeds, self.dt_s)

    def stage_tables(self) -> dict[str, Any]:
        """The multibody plant's tables, the sensor's noise and bias (``sensor``) and the
        wind (``wind``)."""
        return {**super().stage_tables(), "sensor": self._sensor, "wind": self._wind}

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
        """``(Q, V, W)``: the multibody state and the rotors at their hover speeds.

        Raises:
            ConfigError: with a ground plane, a rotor centre that starts on or under it.
        """
        Q, V = super().initial_state(x1, x2)
        if self.aero is not None and self.aero.ground_height_m is not None:
            self._check_above_ground(Q, self.aero.ground_height_m)
        return Q, V, np.tile(self.hover_rotor_speeds(), (Q.shape[0], 1))

    def _check_above_ground(self, Q: np.ndarray, ground_m: float) -> None:
        for q in Q:
            rotation = np.empty((3, 3))
            body_to_world(q, rotation)
            heights = q[2] + self.robot.rotor_positions_m @ rotation[2] - ground_m
            if heights.min() <= 0.0:
                k = int(np.argmin(heights))
                raise ConfigError(
                    f"[aero] ground_height_m = {ground_m!r}: rotor {k + 1}'s centre starts "
                    f"{-heights[k]:.4g} m under the ground plane; the vehicle must start above it"
                )

    def _model_fields(self) -> dict[str, Any]:
        fields = super()._model_fields()
        if self.sensing is not None:
            delay, every = self._sensor_steps
            fields |= {"sensing": True, "sense_delay_steps": delay, "sense_every_steps": every}
        if self.arm_servo is not None and self.arm_servo.torque_max_n_m is not None:
            fields["servo_torque_max_n_m"] = float(self.arm_servo.torque_max_n_m)
        if self.arm_servo is not None and self.arm_servo.speed_max_rad_s is not None:
            fields["servo_speed_max_rad_s"] = float(self.arm_servo.speed_max_rad_s)
        fields |= self._air_fields()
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

    def _air_fields(self) -> dict[str, Any]:
        """The loop model's fields of ``[aero]``: the forces that are on and what they read
        (the rotor drag's ``k_f`` without rotor dynamics: the default top speed's, at which
        the sidecar's ``thrust_max_n`` is made)."""
        aero, robot = self.aero, self.robot
        if aero is None:
            return {}
        fields: dict[str, Any] = {}
        if aero.body_drag:
            drag = read_only(aero.body_drag_coeff_n_s2_m2)
            fields |= {"body_drag": True, "body_drag_coeff": drag}
        if aero.rotor_drag:
            k_f = robot.thrust_limits_n[1] / DEFAULT_SPEED_MAX_RAD_S**2
            fields |= {
                "rotor_drag": True,
                "rotor_drag_coeff": float(aero.rotor_drag_coeff_n_s2_m),
                "rotor_thrust_coeff": read_only(k_f),
            }
        if aero.ground_height_m is not None:
            radius = [r.radius_m for r in robot.sidecar.rotors]
            fields |= {
                "ground_effect": True,
                "ground_height_m": float(aero.ground_height_m),
                "rotor_radius_m": read_only(radius),
            }
        if aero.rotor_drag or aero.ground_effect:
            fields |= {
                "rotor_position_m": read_only(robot.rotor_positions_m),
                "rotor_axis": read_only(robot.rotor_axes),
            }
        return fields
