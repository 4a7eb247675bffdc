"""The rotorcraft control period written in Python, one Pinocchio call at a time: the oracle
the compiled generator (:mod:`aero_pin.kernels.rotorcraft_generator`, run by
:mod:`aero_pin.plants.period`) is checked against bit for bit.

This was the library plants' own ``step`` / ``true_gamma`` / ``log_extra`` before the period
was written once, in the generator. It calls the same small kernels
(:mod:`aero_pin.kernels.rotorcraft`) and the same Pinocchio functions in the same order, but
drives them from Python: per period, the applied thrusts and stage wrenches
(:meth:`PythonPeriod._prepare`), the CF4 step of :class:`aero_pin.dynamics.cf4.CommutatorFreeRK4`
with each plant's stage acceleration (:meth:`_stage_accel`), and the logged signals.

:func:`python_period` turns a built plant into its oracle (same object, same tables), so a
test builds one plant and runs it both ways.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from aero_pin.exceptions import DimensionError
from aero_pin.kernels import rotorcraft as kernels
from aero_pin.kernels.rotorcraft import base_position_batch, servo_accel, twist_at_base
from aero_pin.plants.multibody import MultibodyPlant
from aero_pin.plants.rigid import TY, RigidExactPlant, RigidLumpedPlant, RigidPitchExactPlant
from aero_pin.plants.rotorcraft import RotorcraftPlant, RotorcraftState
from aero_pin.robot.virtual_input import as_thrusts


def contiguous_index(indices: np.ndarray) -> slice | np.ndarray:
    """A slice for contiguous indices (a view, cheaper than fancy indexing), else the indices."""
    idx = np.asarray(indices, dtype=int)
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


class StepInputs(NamedTuple):
    """What one control period applies, at the RK stage-table times (t, t + h/2, t + h).

    Attributes:
        k: the control step.
        thrust: applied rotor thrusts (3, N, n) [N] (a view of an (N, 3, n) array).
        effectiveness: rho per rotor (3, n).
        arm: the scripted arm ``[q, v, a]`` (3, 3 n_arm) [rad, rad/s, rad/s^2].
        wrench: the generalised force on the model per member and stage (N, 3, nv).
        extra: additive base accelerations per member and stage (N, 3, 6), or None.
        servo: the multibody servo's reference, or None.
    """

    k: int
    thrust: np.ndarray
    effectiveness: np.ndarray
    arm: np.ndarray
    wrench: np.ndarray
    extra: np.ndarray | None
    servo: np.ndarray | None


def _rows(row: np.ndarray, n: int) -> np.ndarray:
    """``row`` repeated as an (n, m) array."""
    out = np.empty((n, row.shape[-1]))
    out[:] = row
    return out


class PythonPeriod:
    """The period in Python (see the module docstring); mixed in before a library plant."""

    runs_compiled = False
    """The loops call this period (the Python loop)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._init_python_period()

    def _init_python_period(self) -> None:
        self._healthy = np.ones((3, self.n_rotors))
        self._no_additive = np.zeros((0, 1, 6))
        self._no_torque = np.zeros(3)
        self._no_point = np.zeros((0, 3))
        self._stage_cache = None

    def _servo_terms(self, k: int) -> np.ndarray | None:
        return None if self._servo_table is None else self._servo_table.stages(k)

    def _stage_torque(self, k: int) -> np.ndarray:
        return self._no_torque if self._torque_table is None else self._torque_table.stages(k)

    def _position_point_accel(self, state, a1):
        return None

    def _prepare(self, state: RotorcraftState, k: int, u: np.ndarray) -> StepInputs:
        """The applied thrusts and stage wrenches of period ``k`` for commanded thrusts ``u``."""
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
        held = np.ascontiguousarray(np.broadcast_to(thrust_cmd[:, None, :], (n, 3, self.n_rotors)))
        kernels.prepare_batch(
            held, rho, self._thrust_min, self._thrust_max, self._allocation_t, additive,
            self._pose_array(state), self._com_array, self._com_is_origin, self._fold_mode,
            self._mass, self._inertia, self._stage_torque(k), thrust, wrench, extra,
        )  # fmt: skip
        keeps_extra = self._fold_mode == kernels.FOLD_EXTRA and self._additive is not None
        return StepInputs(
            k, thrust.transpose(1, 0, 2), rho, self._arm.stages(k), wrench,
            extra if keeps_extra else None, self._servo_terms(k),
        )  # fmt: skip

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
        _, a1 = self._first_stage(state, k, u)
        point_accel = self._position_point_accel(state, a1)
        out = np.empty((a1.shape[0], 6))
        kernels.true_gamma_batch(
            self._pose_array(state), state[1], a1, as_thrusts(u, self.n_rotors),
            self._input_allocation, self._gain, self._gyro, float(self.nominal.gravity_m_s2),
            self._com_array, self._com_is_origin,
            self._no_point if point_accel is None else point_accel, out,
        )  # fmt: skip
        return out

    def _q_arm(self, state: RotorcraftState, inputs: StepInputs) -> np.ndarray:
        return _rows(inputs.arm[0, : self.robot.n_arm], state[0].shape[0])

    def _base_position(self, state: RotorcraftState) -> np.ndarray:
        return state[0][:, :3]

    def _arm_torques(self, state: RotorcraftState) -> np.ndarray:
        """The servo's first-stage torques (N, n_arm): zero on a rigid body."""
        return np.zeros((state[0].shape[0], self.robot.n_arm))

    def log_extra(self, state: RotorcraftState, k: int, u: np.ndarray) -> dict[str, np.ndarray]:
        inputs, a1 = self._first_stage(state, k, u)
        return {
            "base_position_m": self._base_position(state),
            "base_quaternion_xyzw": state[0][:, 3:7],
            "q_arm_rad": self._q_arm(state, inputs),
            "q_arm_ref_rad": _rows(inputs.arm[0, : self.robot.n_arm], state[0].shape[0]),
            "arm_torque_n_m": self._arm_torques(state),
            "rotor_thrust_n": inputs.thrust[0],
            "rotor_thrust_cmd_n": as_thrusts(u, self.n_rotors),
            "rotor_effectiveness": _rows(inputs.effectiveness[0], state[0].shape[0]),
            "arm_wrench_body": self._arm_wrench(state, inputs, a1),
            "measured_channels": np.concatenate(self.channels(state), axis=1),
        }


class RigidPeriod(PythonPeriod):
    """A rigid body: the ABA under the stage wrench."""

    def _stage_accel(self, inputs: StepInputs, b: int, j: int, q: np.ndarray, v: np.ndarray):
        return pin.aba(self.model, self.data, q, v, inputs.wrench[b][j], pin.Convention.WORLD)

    def _base_position(self, state: RotorcraftState) -> np.ndarray:
        """Base-link origin = CoM - R c (c: the airframe CoM in the base-link frame)."""
        if self._airframe_com_is_origin:
            return state[0][:, :3]
        out = np.empty((state[0].shape[0], 3))
        base_position_batch(state[0], self._pose_array(state), self._airframe_com, out)
        return out


class LumpedPeriod(RigidPeriod):
    """rigid-lumped and rigid-pitch-exact: the logged arm wrench is the body-y torque."""

    def _arm_wrench(self, state, inputs, a1):
        out = np.zeros((state[0].shape[0], 6))
        if self._torque_table is not None:
            out[:, TY] = self._torque_table.stages(inputs.k)[0]
        return out


class ExactPeriod(RigidPeriod):
    """rigid-exact: the arm reaction by RNEA at every stage."""

    def _init_python_period(self) -> None:
        super()._init_python_period()
        full = self.robot.model
        self._q_full = pin.neutral(full)
        self._v_full = np.zeros(full.nv)
        self._a_full = np.zeros(full.nv)
        n = self.robot.n_arm
        self._arm_slices = (slice(0, n), slice(n, 2 * n), slice(2 * n, 3 * n))
        self._aq = contiguous_index(self.robot.arm_q_idx)
        self._av = contiguous_index(self.robot.arm_v_idx)

    def arm_reaction(self, j_arm: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The arm's wrench on the airframe (6,) [N, N m] for the body state (q, v)."""
        sq, sv, sa = self._arm_slices
        q_full, v_full, a_full = self._q_full, self._v_full, self._a_full
        q_full[3:7] = q[3:7]
        q_full[self._aq] = j_arm[sq]
        twist_at_base(self._twist_to_base, self.reaction.has_offset, v, v_full)
        v_full[self._av] = j_arm[sv]
        a_full[self._av] = j_arm[sa]
        return self.reaction(q_full, v_full, a_full)

    def _stage_accel(self, inputs: StepInputs, b: int, j: int, q: np.ndarray, v: np.ndarray):
        wrench = inputs.wrench[b][j] + self.arm_reaction(inputs.arm[j], q, v)
        return pin.aba(self.model, self.data, q, v, wrench, pin.Convention.WORLD)

    def _arm_wrench(self, state, inputs, a1):
        Q, V = state
        return np.array([self.arm_reaction(inputs.arm[0], Q[b], V[b]) for b in range(len(Q))])


class MultibodyPeriod(PythonPeriod):
    """multibody: ABA, the reusing Minv and the servo's correction at every stage."""

    def _init_python_period(self) -> None:
        super()._init_python_period()
        self._aq = contiguous_index(self.robot.arm_q_idx)
        self._arm_q_array = np.asarray(self.robot.arm_q_idx, dtype=np.int64)
        self._arm_v_array = np.asarray(self.robot.arm_v_idx, dtype=np.int64)
        self._no_extra = np.zeros(6)
        self._stage0_tau: dict[int, np.ndarray] = {}

    def _position_point_accel(self, state: RotorcraftState, a1) -> np.ndarray:
        """World acceleration of the system CoM at the first-stage accelerations."""
        Q, V = state
        out = np.empty((len(Q), 3))
        for b in range(len(Q)):
            out[b] = self.point_at(Q[b], V[b], a1[b]).acom[0]
        return out

    def _stage_accel(self, inputs: StepInputs, b: int, j: int, q: np.ndarray, v: np.ndarray):
        model, data = self.model, self.data
        a0 = pin.aba(model, data, q, v, inputs.wrench[b][j], pin.Convention.WORLD)
        minv = pin.computeMinverse(model, data)
        extra, servo = inputs.extra, inputs.servo
        out, tau = np.empty(model.nv), np.empty(len(self._arm_v_array))
        servo_accel(
            a0, minv, q, v, servo[j], self._arm_q_array, self._arm_v_array, self.kp, self.kd,
            self._no_extra if extra is None else extra[b][j], extra is not None,
            self._closed_form, 0.0, 0.0, tau, out,
        )  # fmt: skip
        if j == 0:  # the first stage's torques are the logged ones
            self._stage0_tau[b] = tau
        return out

    def _q_arm(self, state: RotorcraftState, inputs: StepInputs) -> np.ndarray:
        return state[0][:, self._aq]

    def _arm_torques(self, state: RotorcraftState) -> np.ndarray:
        return np.array([self._stage0_tau[b] for b in range(state[0].shape[0])])

    def _arm_wrench(self, state, inputs, a1):
        Q, V = state
        return np.array([self.reaction(Q[b], V[b], a1[b]) for b in range(len(Q))])


class RigidLumpedPython(LumpedPeriod, RigidLumpedPlant):
    """``rigid-lumped`` with the Python period."""


class RigidPitchExactPython(LumpedPeriod, RigidPitchExactPlant):
    """``rigid-pitch-exact`` with the Python period."""


class RigidExactPython(ExactPeriod, RigidExactPlant):
    """``rigid-exact`` with the Python period."""


class MultibodyPython(MultibodyPeriod, MultibodyPlant):
    """``multibody`` with the Python period."""


PYTHON_PERIODS: dict[type, type] = {
    RigidLumpedPlant: RigidLumpedPython,
    RigidPitchExactPlant: RigidPitchExactPython,
    RigidExactPlant: RigidExactPython,
    MultibodyPlant: MultibodyPython,
}


def python_period(plant: RotorcraftPlant) -> RotorcraftPlant:
    """A copy of ``plant`` that runs the Python period: an instance of the oracle subclass of
    its class sharing its tables and options (its Pinocchio data included)."""
    if isinstance(plant, PythonPeriod):
        return plant
    oracle_cls = PYTHON_PERIODS.get(type(plant))
    if oracle_cls is None:
        raise TypeError(f"no Python period for {type(plant).__name__}")
    oracle = object.__new__(oracle_cls)
    oracle.__dict__.update(plant.__dict__)
    oracle._init_python_period()
    return oracle
