"""Shared parts of the plants driven by rotor thrusts (rigid-lumped, rigid-exact, multibody).

It builds on :func:`aero_pin.robot.virtual_input.virtual_input` (what the nominal model
believes commanded thrusts produce), :class:`aero_pin.dynamics.attitude.Pose` (ZYX Euler
kinematics), :class:`aero_pin.dynamics.cf4.CommutatorFreeRK4` (the integrator) and
:class:`aero_pin.coupling.reaction.ArmReaction` (the arm's reaction wrench).

- :class:`RotorcraftPlant`: the common machinery. Its state is ``(Q, V)``, one Pinocchio
  configuration and velocity per batch member (``(N, nq)``, ``(N, nv)``); members are
  integrated one at a time (Pinocchio works on one state), so a batch equals its members run
  alone bit for bit, and costs N single runs.

Rotor model (every rotorcraft plant): the input ``u`` is the (N, n) array of commanded
thrusts [N] of the robot's n rotors, rotor k in column k - 1. The applied thrust is
``T_k = clip(rho_k(t) * T_cmd_k, T_min_k, T_max_k)``: the effectiveness first (a damaged rotor
makes rho times what it is asked for), then the limits (no rotor makes more than its maximum,
damaged or not). ``rho(t)`` is the effectiveness per rotor: entry k - 1 of the (n,) schedule
is rotor k when the fault acts on rotors; a fault given on channels, or with another number
of entries, is accepted only when it is the same on all its entries (then it is the same loss
on every rotor; the paper scenarios' 10 % is), see :mod:`aero_pin.disturbances.targets`.
An additive-reading :class:`~aero_pin.disturbances.FaultModel` leaves the rotors healthy and
adds its ``additive_accel(t)`` to the channel accelerations, as the paper plant does.

Additive channel accelerations (noise d, additive fault): ``d_i`` is an acceleration on
channel i. The linear part is added to the world-frame acceleration of the airframe CoM, the
angular part to the Euler-angle accelerations, i.e. to the body angular acceleration as
``W(phi, theta) d``. The conversion to the body frame uses the attitude at the start of each
control period and is held over it, like the input (the noise itself is held at 100 Hz; the
held conversion is off by O(h |omega|) ~ 1e-3 of d inside a 1 ms period).
"""

from __future__ import annotations

from abc import abstractmethod
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from aero_pin.coupling.arm_motion import CycloidMotion
from aero_pin.coupling.reaction import ArmReaction
from aero_pin.disturbances import (
    Disturbance,
    FaultModel,
    FaultTarget,
    NoDisturbance,
    SumOfDisturbances,
)
from aero_pin.disturbances.targets import effectiveness_for
from aero_pin.dynamics.attitude import Pose, cross, quaternion_from_euler
from aero_pin.dynamics.cf4 import CommutatorFreeRK4
from aero_pin.exceptions import DimensionError
from aero_pin.kernels import rotorcraft as kernels
from aero_pin.kernels.pose import POSE_SIZE, poses_of
from aero_pin.kernels.rotorcraft import RIGID
from aero_pin.params import ChannelVehicle
from aero_pin.plants.base import ChannelModel, Plant
from aero_pin.plants.loop_model import RotorcraftModel, read_only
from aero_pin.plants.time_table import StageTable
from aero_pin.robot.loader import AerialRobot
from aero_pin.robot.virtual_input import as_thrusts
from aero_pin.timing import Timing

RotorcraftState = tuple[np.ndarray, np.ndarray]
"""``(Q, V)``: Pinocchio configurations (N, nq) and velocities (N, nv), one row per member.

Treat a state as immutable: ``step`` returns a new one, and the per-state caches (poses,
channels, first RK stage) are keyed on the tuple's identity."""


def contiguous_index(indices: np.ndarray) -> slice | np.ndarray:
    """A slice for contiguous indices (a view, cheaper than fancy indexing), else the indices."""
    idx = np.asarray(indices, dtype=int)
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


class StepInputs(NamedTuple):
    """What one control period applies, at the RK stage-table times (t, t + h/2, t + h).

    The Python loop builds one per period (:meth:`RotorcraftPlant._prepare`).

    Attributes:
        k: the control step.
        thrust: applied rotor thrusts (3, N, n) [N] (a view of an (N, 3, n) array).
        effectiveness: rho per rotor (3, n).
        arm: the scripted arm ``[q, v, a]`` (3, 3 n_arm) [rad, rad/s, rad/s^2].
        wrench: the generalised force on the model per member and stage (N, 3, nv)
            [N, N m]: the rotors' on the base joint plus what the plant folds in.
        extra: additive base accelerations per member and stage (N, 3, 6), or None.
        servo: plant-specific time-only terms (the multibody servo's reference), or None.
    """

    k: int
    thrust: np.ndarray
    effectiveness: np.ndarray
    arm: np.ndarray
    wrench: np.ndarray
    extra: np.ndarray | None
    servo: np.ndarray | None


class RotorcraftPlant(Plant[RotorcraftState]):
    """Common machinery of the plants driven by n rotor thrusts (see the module docstring).

    A subclass gives its Pinocchio model, the airframe CoM in the model's base frame, the
    allocation about the base origin, and :meth:`_stage_accel`; a rigid body sets
    :attr:`_fold_mode` (and :attr:`_torque_table` for a time-only body-y torque). The glue around
    the Pinocchio calls is :mod:`aero_pin.kernels.rotorcraft`.

    Args:
        robot: the aerial robot (rotor layout, limits, arm).
        params: the vehicle the nominal channel model is built from (m_T, Table 1 inertia).
        model: the plant's Pinocchio model (free-flyer base first).
        com_in_base_m: the airframe CoM in the model's base frame (3,) [m].
        base_allocation: (6, n) thrusts -> wrench on the base joint, about its origin.
        fault: effectiveness schedule (read per rotor) and its reading.
        noise: additive channel accelerations (N or 1 rows) [m/s^2, rad/s^2].
        arm_motion: the scripted arm motion.
        dt_s, duration_s: control period and run length [s].
    """

    name = "rotorcraft"
    position_point = "airframe CoM"
    """What the position channels measure."""
    robot: AerialRobot
    """The robot flown (never None on a rotorcraft plant)."""
    _fold_mode = kernels.FOLD_EXTRA
    """What :func:`aero_pin.kernels.rotorcraft.prepare_batch` does with the additive
    accelerations: keep them as base accelerations (default) or fold them into a rigid
    body's wrench (with :attr:`_mass` and :attr:`_inertia`)."""
    _mass = 0.0
    _inertia = np.zeros((3, 3))
    _torque_table: StageTable | None = None
    """A rigid body's time-only body-y torque [N m] (the lumped arm term), or None."""
    _servo_table: StageTable | None = None
    """The multibody servo's time-only reference, or None."""

    def __init__(
        self,
        robot: AerialRobot,
        params: ChannelVehicle,
        model: pin.Model,
        com_in_base_m: np.ndarray,
        base_allocation: np.ndarray,
        fault: FaultModel | None,
        noise: Disturbance | None,
        arm_motion: CycloidMotion | None,
        dt_s: float,
        duration_s: float,
    ) -> None:
        self.robot = robot
        self.params = params
        self.nominal = ChannelModel.from_params(params)
        self.model = model
        self.data = model.createData()
        self.timing = Timing(duration_s, dt_s)
        self.fault = fault or FaultModel()
        self.arm_motion = arm_motion or CycloidMotion()
        if len(self.arm_motion.q0_rad) != robot.n_arm:
            raise DimensionError(
                f"the arm motion drives {len(self.arm_motion.q0_rad)} joints but "
                f"{robot.name!r} has {robot.n_arm} arm joints"
            )
        cx, cy, cz = (float(c) for c in com_in_base_m)
        self._com = (cx, cy, cz)
        self._com_is_origin = not any(self._com)
        # thrusts -> generalised force on the whole model (zero on the arm joints), so a stage
        # row can go to ABA as it is
        self.n_rotors = robot.n_rotors
        allocation = np.zeros((model.nv, self.n_rotors))
        allocation[:6] = base_allocation
        self._allocation_t = np.ascontiguousarray(allocation.T)
        self._thrust_min, self._thrust_max = robot.thrust_limits_n
        self._input_allocation = np.ascontiguousarray(robot.allocation[2:6], dtype=float)
        self._cf4 = CommutatorFreeRK4(model, self.dt_s)
        last = self.timing.n_steps
        rho = effectiveness_for(
            self.fault, FaultTarget.ROTORS, self.n_rotors, self.timing, self.name
        )
        self._rho = None if rho is None else StageTable(rho, self.dt_s, last)
        additive = SumOfDisturbances((self.fault.additive, noise or NoDisturbance()))
        self._additive = StageTable(additive, self.dt_s, last) if additive.terms else None
        motion = self.arm_motion
        self._arm = StageTable(lambda t: np.concatenate(motion(t), axis=-1), self.dt_s, last)
        self._healthy = np.ones((3, self.n_rotors))
        self._no_additive = np.zeros((0, 1, 6))
        self._no_torque = np.zeros(3)
        self._com_array = np.array(self._com)
        self._gyro = np.ascontiguousarray(self.nominal.gyro_coeff, dtype=float)
        self._gain = np.ascontiguousarray(self.nominal.input_gain, dtype=float)
        self._no_point = np.zeros((0, 3))
        self._pose_array_cache: tuple | None = None
        self._channel_cache: tuple | None = None
        self._stage_cache: tuple | None = None

    # -- state <-> channels ------------------------------------------------------------------

    def _arm_start(self) -> tuple[list[float], list[float]]:
        """The arm part of (q, v) at the motion's start, at rest (empty for rigid plants)."""
        return [], []

    def initial_state(self, x1: np.ndarray, x2: np.ndarray) -> RotorcraftState:
        x1 = np.asarray(x1, dtype=float)
        x2 = np.asarray(x2, dtype=float)
        if x1.ndim != 2 or x1.shape[1] != 6 or x2.shape != x1.shape:
            raise DimensionError(f"x1 {x1.shape} and x2 {x2.shape} must both be (N, 6)")
        q_arm, v_arm = self._arm_start()
        rows_q, rows_v = [], []
        for pos, rate in zip(x1.tolist(), x2.tolist(), strict=True):
            quat = quaternion_from_euler(*pos[3:])
            pose = Pose(*quat)
            omega = pose.body_rates(*rate[3:])
            # base origin = CoM - R c; its body velocity = R^T v_c - omega x c
            offset = pose.to_world(self._com)
            origin = [p - o for p, o in zip(pos[:3], offset, strict=True)]
            v_body = pose.to_body(rate[:3])
            spin = cross(omega, self._com)
            rows_q.append([*origin, *quat, *q_arm])
            rows_v.append([*(a - b for a, b in zip(v_body, spin, strict=True)), *omega, *v_arm])
        return np.array(rows_q), np.array(rows_v)

    def _pose_array(self, state: RotorcraftState) -> np.ndarray:
        """The poses of the members (N, 13) (:mod:`aero_pin.kernels.pose`), cached per state
        (the channels fill the same cache)."""
        cache = self._pose_array_cache
        if cache is not None and cache[0] is state:
            return cache[1]
        poses = np.empty((state[0].shape[0], POSE_SIZE))
        poses_of(state[0], poses)
        self._pose_array_cache = (state, poses)
        return poses

    def channels(self, state: RotorcraftState) -> tuple[np.ndarray, np.ndarray]:
        """CoM position [m] and ZYX angles [rad]; CoM world velocity [m/s], angle rates [rad/s]."""
        cache = self._channel_cache
        if cache is not None and cache[0] is state:
            return cache[1]
        Q, V = state
        n = Q.shape[0]
        poses, x1, x2 = np.empty((n, POSE_SIZE)), np.empty((n, 6)), np.empty((n, 6))
        kernels.channels_batch(Q, V, self._com_array, self._com_is_origin, poses, x1, x2)
        point = self._position_point(state)
        if point is not None:
            x1[:, :3], x2[:, :3] = point
        self._pose_array_cache = (state, poses)
        self._channel_cache = (state, (x1, x2))
        return x1, x2

    def _position_point(self, state: RotorcraftState):
        """Hook: ``(position, velocity)`` (N, 3) each, world frame, of the point the position
        channels measure when it is not fixed on the airframe; None (the default) measures
        the fixed point ``com_in_base_m``."""
        return None

    def _position_point_accel(self, state: RotorcraftState, a1: list[np.ndarray]):
        """Hook: world acceleration (N, 3) of :meth:`_position_point` at the accelerations
        ``a1``; None with the default fixed point."""
        return None

    def rotations(self, state: RotorcraftState) -> np.ndarray:
        """The airframe attitudes R_body_to_world (N, 3, 3)."""
        return self._pose_array(state)[:, :9].reshape(-1, 3, 3)

    # -- per-period inputs -------------------------------------------------------------------

    def _servo_terms(self, k: int) -> np.ndarray | None:
        """The multibody servo's time-only terms of period k (:attr:`_servo_table`), or None."""
        return None if self._servo_table is None else self._servo_table.stages(k)

    reaction: ArmReaction | None = None
    """The arm's reaction wrench model, on the plants that compute it (rigid-exact,
    multibody); its Pinocchio model and data are the ones the plant's RNEA runs on."""

    def loop_model(self) -> RotorcraftModel:
        """The run's constants as a :class:`RotorcraftModel` (built afresh: a test may change
        a plant's option after construction)."""
        return RotorcraftModel(**self._model_fields())

    def _model_fields(self) -> dict[str, Any]:
        """The :class:`RotorcraftModel` fields every rotorcraft plant shares; a subclass adds
        its own."""
        robot = self.robot
        return {
            "kind": RIGID,
            "n_rotors": self.n_rotors,
            "arm_q_idx": read_only(robot.arm_q_idx, np.int64),
            "arm_v_idx": read_only(robot.arm_v_idx, np.int64),
            "gravity_m_s2": float(self.nominal.gravity_m_s2),
            "input_gain": read_only(self._gain),
            "gyro_coeff": read_only(self._gyro),
            "channel_point_m": read_only(self._com_array),
            "thrust_min_n": read_only(self._thrust_min),
            "thrust_max_n": read_only(self._thrust_max),
            "allocation_t": read_only(self._allocation_t),
            "input_allocation": read_only(self._input_allocation),
            "cf4_constants": read_only(self._cf4.constants),
            "fold_mode": self._fold_mode,
            "has_extra": self._additive is not None and self._fold_mode == kernels.FOLD_EXTRA,
        }

    def stage_tables(self) -> dict[str, StageTable | None]:
        """The plant's time-only stage tables: effectiveness ``rho``, ``additive``
        accelerations, scripted ``arm`` motion, the rigid body's ``torque`` and the
        multibody ``servo`` reference (None for one the plant does not have). Their rows are
        what :meth:`_prepare` reads for a period (and the compiled loop reads a chunk at a
        time)."""
        return {
            "rho": self._rho,
            "additive": self._additive,
            "arm": self._arm,
            "torque": self._torque_table,
            "servo": self._servo_table,
        }

    def _stage_torque(self, k: int) -> np.ndarray:
        """The time-only body-y torque per RK stage (3,) [N m] a rigid body adds to its
        wrench (:attr:`_torque_table`; zeros without one)."""
        return self._no_torque if self._torque_table is None else self._torque_table.stages(k)

    def _prepare(self, state: RotorcraftState, k: int, u: np.ndarray) -> StepInputs:
        """The applied thrusts and stage wrenches of period ``k`` for commanded thrusts ``u``:
        ``T = clip(rho T_cmd, T_min, T_max)`` per stage, the wrench of the thrusts on the
        model, and the additive channel accelerations as base accelerations
        ``[R^T d_lin - W d_ang x c ; W d_ang]`` (held at the period's starting attitude),
        kept apart or folded into a rigid body's wrench (:attr:`_fold_mode`)."""
        thrust_cmd = as_thrusts(u, self.n_rotors)
        n = state[0].shape[0]
        if thrust_cmd.shape[0] != n:
            raise DimensionError(f"u has {thrust_cmd.shape[0]} rows but the state has {n} members")
        rho = self._healthy if self._rho is None else self._rho.stages(k)
        if self._additive is None:
            additive = self._no_additive
        else:
            additive = self._additive.stages(k).reshape(3, -1, 6)
            if additive.shape[1] not in (1, n):
                raise DimensionError(
                    f"the additive accelerations have {additive.shape[1]} rows but the state "
                    f"has {n} members; give one noise seed per member"
                )
        nv = self._allocation_t.shape[1]
        thrust, wrench = np.empty((n, 3, self.n_rotors)), np.empty((n, 3, nv))
        extra = np.empty((n, 3, 6))
        kernels.prepare_batch(
            thrust_cmd,
            rho,
            self._thrust_min,
            self._thrust_max,
            self._allocation_t,
            additive,
            self._pose_array(state),
            self._com_array,
            self._com_is_origin,
            self._fold_mode,
            self._mass,
            self._inertia,
            self._stage_torque(k),
            thrust,
            wrench,
            extra,
        )
        keeps_extra = self._fold_mode == kernels.FOLD_EXTRA and self._additive is not None
        arm = self._arm.stages(k)
        return StepInputs(
            k,
            thrust.transpose(1, 0, 2),
            rho,
            arm,
            wrench,
            extra if keeps_extra else None,
            self._servo_terms(k),
        )

    # -- dynamics ----------------------------------------------------------------------------

    @abstractmethod
    def _stage_accel(self, inputs: StepInputs, b: int, j: int, q: np.ndarray, v: np.ndarray):
        """Acceleration (nv,) of member ``b`` at stage-table index ``j`` and state (q, v)."""

    def _first_stage(self, state: RotorcraftState, k: int, u: np.ndarray):
        """(inputs, a1): the period's inputs and first-stage accelerations (N, nv), cached."""
        key = np.ascontiguousarray(u, dtype=float).tobytes()
        cache = self._stage_cache
        if cache is not None and cache[0] is state and cache[1] == k and cache[2] == key:
            return cache[3], cache[4]
        inputs = self._prepare(state, k, u)
        Q, V = state
        a1 = np.array([self._stage_accel(inputs, b, 0, Q[b], V[b]) for b in range(Q.shape[0])])
        self._stage_cache = (state, k, key, inputs, a1)
        return inputs, a1

    def step(self, state: RotorcraftState, k: int, u: np.ndarray) -> RotorcraftState:
        inputs, a1 = self._first_stage(state, k, u)
        Q, V = state
        q_next, v_next = np.empty_like(Q), np.empty_like(V)
        cf4, accel = self._cf4.step, self._stage_accel
        for b in range(Q.shape[0]):

            def member_accel(j, q, v, b=b):
                return accel(inputs, b, j, q, v)

            q_next[b], v_next[b] = cf4(Q[b], V[b], member_accel, a1[b])
        return q_next, v_next

    def true_gamma(self, state: RotorcraftState, k: int, u: np.ndarray) -> np.ndarray:
        """``xdd - f(x2) - g * u_virtual``, (N, 6).

        ``xdd``: the CoM's world acceleration and the Euler-angle accelerations at the first
        RK stage of the coming period (applied thrust, faults, arm, held additive
        accelerations). ``f``, ``g``: ``self.nominal``. ``u_virtual``: what the commanded
        thrusts ``u`` amount to in the nominal model, as :func:`virtual_input` computes it.
        Scalar arithmetic per member (a test checks it against those functions).
        """
        _, a1 = self._first_stage(state, k, u)
        point_accel = self._position_point_accel(state, a1)
        out = np.empty((a1.shape[0], 6))
        kernels.true_gamma_batch(
            self._pose_array(state),
            state[1],
            a1,
            as_thrusts(u, self.n_rotors),
            self._input_allocation,
            self._gain,
            self._gyro,
            float(self.nominal.gravity_m_s2),
            self._com_array,
            self._com_is_origin,
            self._no_point if point_accel is None else point_accel,
            out,
        )
        return out

    # -- logging -----------------------------------------------------------------------------

    def _q_arm(self, state: RotorcraftState, inputs: StepInputs) -> np.ndarray:
        """Arm joint angles to log (N, n_arm) [rad]: the scripted motion by default."""
        return _rows(inputs.arm[0, : self.robot.n_arm], state[0].shape[0])

    @abstractmethod
    def _arm_wrench(self, state: RotorcraftState, inputs: StepInputs, a1: list[np.ndarray]):
        """The arm's reaction on the airframe (N, 6) [N, N m], body frame, about its CoM."""

    def _base_position(self, state: RotorcraftState) -> np.ndarray:
        """Base-link origin in the world (N, 3) [m]."""
        return state[0][:, :3]

    def log_extra(self, state: RotorcraftState, k: int, u: np.ndarray) -> dict[str, np.ndarray]:
        """The plant's signals of :data:`aero_pin.plants.signals.ROTORCRAFT_SIGNALS` (all but
        the cascade's attitude reference) at sample ``k``."""
        inputs, a1 = self._first_stage(state, k, u)
        return {
            "base_position_m": self._base_position(state),
            "base_quaternion_xyzw": state[0][:, 3:7],
            "q_arm_rad": self._q_arm(state, inputs),
            "rotor_thrust_n": inputs.thrust[0],
            "rotor_effectiveness": _rows(inputs.effectiveness[0], state[0].shape[0]),
            "arm_wrench_body": self._arm_wrench(state, inputs, a1),
        }


def _rows(row: np.ndarray, n: int) -> np.ndarray:
    """``row`` repeated as an (n, m) array."""
    out = np.empty((n, row.shape[-1]))
    out[:] = row
    return out
