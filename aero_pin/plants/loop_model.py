"""The constants of one rotorcraft run, as the compiled loop reads them: :class:`RotorcraftModel`.

Each rotorcraft plant builds its own (:meth:`aero_pin.plants.rotorcraft.RotorcraftPlant.loop_model`)
from the physics it implements; :func:`aero_pin.kernels.loop_layout.pack_model` packs
it for the kernels (docs/design.md 4.11).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aero_pin.coupling.reaction import ArmReaction


def read_only(array: Any, dtype: type = float) -> np.ndarray:
    """A read-only copy of ``array`` (float64 unless ``dtype`` says otherwise)."""
    out: np.ndarray = np.array(array, dtype=dtype)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class RotorcraftModel:
    """The constants of one rotorcraft run, sized from the robot (after MuJoCo's model / data
    split: this is the model; the state and the loop's work arrays are the data).

    Each plant builds its own (:meth:`RotorcraftPlant.loop_model`) from the physics it
    implements; the compiled loop packs it for its kernels
    (:func:`aero_pin.kernels.loop_layout.pack_model`) and reads nothing else of the
    plant but its public Pinocchio calls. Arrays are read-only.

    Attributes:
        kind: :data:`~aero_pin.kernels.rotorcraft.RIGID`, ``RIGID_EXACT`` or ``MULTIBODY``.
        n_rotors: rotors of the robot; every rotor array is this wide.
        arm_q_idx, arm_v_idx: the arm joints' indices in the plant's q and v (empty arrays
            for a rigid body: then they index the full robot's model).
        gravity_m_s2: |g| of the nominal model [m/s^2].
        input_gain, gyro_coeff: the nominal channel model's g and Euler coefficients (6,).
        channel_point_m: the point the position channels measure, in the base frame (3,)
            [m] (the system CoM at the arm's start on multibody, else the airframe CoM).
        thrust_min_n, thrust_max_n: rotor limits (n,) [N].
        allocation_t: thrusts -> generalised force on the plant's model (n, nv).
        input_allocation: thrusts -> the paper's inputs U_z (the body-z force) and the body
            torques about the airframe CoM (4, n): allocation rows 2..5.
        cf4_constants: the integrator's constants (:mod:`aero_pin.kernels.lie_group`).
        fold_mode: what the additive accelerations become
            (:data:`aero_pin.kernels.rotorcraft.FOLD_EXTRA` or ``FOLD_RIGID``).
        has_extra: additive accelerations are kept as base accelerations (FOLD_EXTRA with
            some additive term).
        mass_kg, inertia_kg_m2: a rigid body's mass [kg] and inertia (3, 3) [kg m^2].
        base_offset_m: a rigid body's airframe CoM in the base-link frame (3,) [m] when it is
            off the origin (the logged base position is then ``Q - R c``), else None.
        arm_from_state: the logged arm angles are the state's (multibody), else the script's.
        servo_kp, servo_kd: the multibody arm servo's gains [1/s^2], [1/s].
        servo_closed_form: solve the servo for one or two joints in closed form.
        servo_torque_max_n_m: the servo's joint torque limit [N m] (0: none).
        servo_speed_max_rad_s: the servo's joint speed limit [rad/s] (0: none).
        twist_to_base: rigid-exact: the airframe twist at its CoM -> at the base-link
            origin (6, 6), else None.
        reaction: the arm's reaction wrench model (rigid-exact, multibody), else None.
        rotor_lag: the rotors' speeds lag their command (the vehicle plant's rotor
            dynamics, :mod:`aero_pin.vehicle.rotor_dynamics`); then
            ``rotor_tau_up_s``, ``rotor_tau_down_s`` [s], ``rotor_slew_rad_s2`` [rad/s^2]
            (0: none), and per rotor ``rotor_thrust_coeff`` [N s^2/rad^2],
            ``rotor_speed_min_rad_s`` and ``rotor_speed_max_rad_s`` (n,) [rad/s].
        sensing: the controller and observer see a measured state (the vehicle plant's
            ``[sensing]``, :mod:`aero_pin.vehicle.sensing`), delayed by
            ``sense_delay_steps`` samples and updated every ``sense_every_steps``.
        body_drag: the body drags in the wind (the vehicle plant's ``[aero]``,
            :mod:`aero_pin.vehicle.air`), with ``body_drag_coeff`` per body axis (3,)
            [N s^2/m^2], at ``channel_point_m``.
        rotor_drag: each rotor drags in the wind, ``rotor_drag_coeff`` [N s^2/m] times its
            speed (from ``rotor_thrust_coeff``, which it then needs) times its centre's
            air-relative velocity off its axis.
        ground_effect: the rotors' thrusts grow near the ground plane at ``ground_height_m``
            [m] (world z), by rotor radius ``rotor_radius_m`` (n,) [m].
        rotor_position_m, rotor_axis: the rotor centres [m] and thrust axes in the base frame
            (n, 3), with the rotor drag or the ground effect.
    """

    kind: int
    n_rotors: int
    arm_q_idx: np.ndarray
    arm_v_idx: np.ndarray
    gravity_m_s2: float
    input_gain: np.ndarray
    gyro_coeff: np.ndarray
    channel_point_m: np.ndarray
    thrust_min_n: np.ndarray
    thrust_max_n: np.ndarray
    allocation_t: np.ndarray
    input_allocation: np.ndarray
    cf4_constants: np.ndarray
    fold_mode: int
    has_extra: bool
    mass_kg: float = 0.0
    inertia_kg_m2: np.ndarray = field(default_factory=lambda: read_only(np.zeros((3, 3))))
    base_offset_m: np.ndarray | None = None
    arm_from_state: bool = False
    servo_kp: float = 0.0
    servo_kd: float = 0.0
    servo_closed_form: bool = True
    servo_torque_max_n_m: float = 0.0
    servo_speed_max_rad_s: float = 0.0
    twist_to_base: np.ndarray | None = None
    reaction: ArmReaction | None = None
    rotor_lag: bool = False
    rotor_tau_up_s: float = 0.0
    rotor_tau_down_s: float = 0.0
    rotor_slew_rad_s2: float = 0.0
    rotor_thrust_coeff: np.ndarray | None = None
    rotor_speed_min_rad_s: np.ndarray | None = None
    rotor_speed_max_rad_s: np.ndarray | None = None
    sensing: bool = False
    sense_delay_steps: int = 0
    sense_every_steps: int = 1
    body_drag: bool = False
    body_drag_coeff: np.ndarray | None = None
    rotor_drag: bool = False
    rotor_drag_coeff: float = 0.0
    ground_effect: bool = False
    ground_height_m: float = 0.0
    rotor_radius_m: np.ndarray | None = None
    rotor_position_m: np.ndarray | None = None
    rotor_axis: np.ndarray | None = None

    @property
    def n_arm(self) -> int:
        """Number of arm joints."""
        return len(self.arm_q_idx)

    @property
    def channel_point_is_origin(self) -> bool:
        """The position channels measure the base-link origin itself."""
        return not np.any(self.channel_point_m)

    @property
    def reaction_to_com(self) -> np.ndarray | None:
        """The arm reaction's wrench map to the airframe CoM (6, 6), or None without one."""
        return None if self.reaction is None else self.reaction.to_com
