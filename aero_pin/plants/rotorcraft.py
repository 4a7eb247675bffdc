"""Shared parts of the plants driven by rotor thrusts (rigid-lumped, rigid-exact, multibody).

It builds on :func:`aero_pin.robot.virtual_input.virtual_input` (what the nominal model
believes commanded thrusts produce), :class:`aero_pin.dynamics.attitude.Pose` (ZYX Euler
kinematics), :class:`aero_pin.dynamics.cf4.CommutatorFreeRK4` (the integrator) and
:class:`aero_pin.coupling.reaction.ArmReaction` (the arm's reaction wrench).

- :class:`RotorcraftPlant`: the common machinery. Its state is ``(Q, V)``, one Pinocchio
  configuration and velocity per batch member (``(N, nq)``, ``(N, nv)``); members are
  integrated one at a time (Pinocchio works on one state), so a batch equals its members run
  alone bit for bit, and costs N single runs. Its period is the compiled generator of
  :mod:`aero_pin.kernels.rotorcraft_generator`, run by :mod:`aero_pin.plants.period`.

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
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from aero_pin.compiled_form import overrides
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
from aero_pin.exceptions import ConfigError, DimensionError
from aero_pin.kernels import rotorcraft as kernels
from aero_pin.kernels.pose import POSE_SIZE, poses_of
from aero_pin.kernels.rotorcraft import RIGID
from aero_pin.params import ChannelVehicle
from aero_pin.plants.base import ChannelModel, Plant
from aero_pin.plants.loop_model import RotorcraftModel, read_only
from aero_pin.plants.period import (
    Buffers,
    LawBlock,
    ObserverBlock,
    Pauses,
    PeriodOutcome,
    PeriodRunner,
)
from aero_pin.plants.time_table import StageTable
from aero_pin.robot.loader import AerialRobot
from aero_pin.robot.virtual_input import as_thrusts
from aero_pin.timing import Timing

RotorcraftState = tuple[np.ndarray, ...]
"""``(Q, V)``: Pinocchio configurations (N, nq) and velocities (N, nv), one row per member;
the vehicle plant adds its rotor speeds ``W`` (N, n) [rad/s] as ``(Q, V, W)``.

Treat a state as immutable: ``step`` returns a new one, and the per-state caches (poses,
channels, first RK stage) are keyed on the tuple's identity."""


class RotorcraftPlant(Plant[RotorcraftState]):
    """Common machinery of the plants driven by n rotor thrusts (see the module docstring).

    A subclass gives its Pinocchio model, the airframe CoM in the model's base frame, the
    allocation about the base origin, its :class:`RotorcraftModel` fields
    (:meth:`_model_fields`), the Pinocchio results its period reads
    (:meth:`result_buffers`) and its calls at the generator's pauses (:meth:`pause_calls`);
    a rigid body sets :attr:`_fold_mode` (and :attr:`_torque_table` for a time-only body-y
    torque). The period itself is the compiled generator
    (:mod:`aero_pin.kernels.rotorcraft_generator`), which :meth:`step`, :meth:`true_gamma`
    and :meth:`log_extra` run one period at a time (:meth:`period`).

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
        self._com_array = np.array(self._com)
        self._gyro = np.ascontiguousarray(self.nominal.gyro_coeff, dtype=float)
        self._gain = np.ascontiguousarray(self.nominal.input_gain, dtype=float)
        self._pose_array_cache: tuple | None = None
        self._channel_cache: tuple | None = None
        self._period_cache: tuple | None = None
        self._runners: dict[int, PeriodRunner] = {}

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
        Q, V = state[0], state[1]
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

    def rotations(self, state: RotorcraftState) -> np.ndarray:
        """The airframe attitudes R_body_to_world (N, 3, 3)."""
        return self._pose_array(state)[:, :9].reshape(-1, 3, 3)

    # -- per-period inputs -------------------------------------------------------------------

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

    def stage_tables(self) -> dict[str, Any]:
        """The plant's time-only stage tables: effectiveness ``rho``, ``additive``
        accelerations, scripted ``arm`` motion, the rigid body's ``torque`` and the
        multibody ``servo`` reference (None for one the plant does not have). The generator
        reads their rows a chunk (or one period) at a time."""
        return {
            "rho": self._rho,
            "additive": self._additive,
            "arm": self._arm,
            "torque": self._torque_table,
            "servo": self._servo_table,
        }

    # -- the control period (run by the compiled generator) ---------------------------------

    def result_buffers(self, n_batch: int) -> Buffers:
        """The Pinocchio results the period reads (:data:`aero_pin.plants.period.Buffers`):
        the stage ABA's ``ddq``; a subclass adds its own."""
        model, data = self.model, self.data
        q = pin.neutral(model)
        v, a = np.linspace(0.1, 0.6, model.nv), np.linspace(1.0, 2.0, model.nv)

        def aba() -> np.ndarray:
            return pin.aba(model, data, q, v, a, pin.Convention.WORLD)

        return {"ddq": (lambda: data.ddq, aba)}

    @abstractmethod
    def pause_calls(self, pauses: Pauses) -> dict[int, Callable[[], None]]:
        """The plant's Pinocchio calls for the generator's pauses, for every member:
        ``calls[event]()`` for each stage s (event s; rigid-exact also ``RNEA + s``), and
        optionally ``MOVE`` (after the configuration's final move) and ``LOG`` (a logged
        sample's calls after the first stage). Each call reads and writes the arrays of
        ``pauses`` (:class:`aero_pin.plants.period.Pauses`)."""

    def period(
        self, state: RotorcraftState, k: int, u: np.ndarray, log: bool = True
    ) -> PeriodOutcome:
        """Period ``k`` from ``state`` under the commanded thrusts ``u`` (N, n) [N]: the
        generator of the compiled loop run for one period
        (:class:`~aero_pin.plants.period.PeriodOutcome`), cached for the last (state, k, u).
        It is integrated unless ``k`` is the plant's last sample, and logged when ``log``
        (the true gamma and the plant's signals)."""
        thrust_cmd = as_thrusts(u, self.n_rotors)
        n = state[0].shape[0]
        if thrust_cmd.shape[0] != n:
            raise DimensionError(f"u has {thrust_cmd.shape[0]} rows but the state has {n} members")
        key = thrust_cmd.tobytes()
        cache = self._period_cache
        if cache is not None and cache[0] is state and cache[1] == k and cache[2] == key:
            outcome = cache[3]
            if outcome.true_gamma is not None or not log:
                return outcome
        runner = self._runners.get(n)
        if runner is None:
            buffer = np.empty((1, n, 36))
            runner = PeriodRunner(self, n, LawBlock.given(n), ObserverBlock.none(n), buffer)
            self._runners[n] = runner
        outcome = runner.period(state, k, thrust_cmd, k < self.timing.n_steps, log)
        self._period_cache = (state, k, key, outcome)
        return outcome

    @property
    def runs_compiled(self) -> bool:
        """True: the compiled loop runs this period (it is the generator), unless a subclass
        replaces one of its public methods (then the Python loop calls them)."""
        return not overrides(
            self, RotorcraftPlant, ("step", "true_gamma", "log_extra", "period", "channels")
        )

    def step(self, state: RotorcraftState, k: int, u: np.ndarray) -> RotorcraftState:
        if not 0 <= k < self.timing.n_steps:
            raise ConfigError(
                f"step k = {k}: the plant was built for steps 0 .. {self.timing.n_steps - 1} "
                "(its last sample is only sampled, never integrated)"
            )
        next_state = self.period(state, k, u, log=False).next_state
        assert next_state is not None  # k < n_steps: the period was integrated
        return next_state

    def true_gamma(self, state: RotorcraftState, k: int, u: np.ndarray) -> np.ndarray:
        """``xdd - f(x2) - g * u_virtual``, (N, 6).

        ``xdd``: the channel point's world acceleration and the Euler-angle accelerations at
        the first RK stage of the coming period (applied thrust, faults, arm, held additive
        accelerations). ``f``, ``g``: ``self.nominal``. ``u_virtual``: what the commanded
        thrusts ``u`` amount to in the nominal model, as :func:`virtual_input` computes it.
        """
        gamma = self.period(state, k, u).true_gamma
        assert gamma is not None  # a logged period
        return gamma

    def log_extra(self, state: RotorcraftState, k: int, u: np.ndarray) -> dict[str, np.ndarray]:
        """The plant's signals of :data:`aero_pin.plants.signals.ROTORCRAFT_SIGNALS` (all but
        the cascade's attitude reference) at sample ``k``."""
        signals = self.period(state, k, u).signals
        assert signals is not None  # a logged period
        return signals
