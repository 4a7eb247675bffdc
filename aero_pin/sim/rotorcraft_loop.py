"""The compiled rotorcraft closed loop: a rotorcraft plant, a built-in cascade and observer.

:func:`aero_pin.sim.loop.run_closed_loop` hands a run here when :func:`rotorcraft_parts`
finds compiled forms for every part: a built-in rotorcraft plant (``rigid-lumped``,
``rigid-pitch-exact``, ``rigid-exact``, ``multibody``; exactly these classes, since a
subclass may override a method), a :class:`~aero_pin.control.cascade.CascadeLaw` around the
NFTSMC or the SMC without feed-forward, and a built-in observer.

Per sample the loop makes two compiled calls (:mod:`aero_pin.kernels.rotorcraft_loop`) and
the plant's Pinocchio calls between them, in the order of the Python loop, so that the two
loops log the same bits and stop a diverging run at the same sample (tested). The Pinocchio
calls are the plant's own methods (``_stage_accel``, ``_position_point``, ``_arm_wrench``);
the CF4 step is :meth:`aero_pin.dynamics.cf4.CommutatorFreeRK4.advance`; the time-only inputs
are read a chunk of the plant's stage tables at a time
(:meth:`aero_pin.plants.time_table.StageTable.chunk`, the chunks its ``stages`` reads).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from aero_pin import interrupts
from aero_pin.control.cascade import KERNEL_CONTROLLERS, CascadeLaw
from aero_pin.control.feedforward import FeedForward
from aero_pin.exceptions import DimensionError
from aero_pin.kernels import observers as observer_kernels
from aero_pin.kernels import rotorcraft_loop as kernels
from aero_pin.kernels.pose import POSE_SIZE
from aero_pin.kernels.rotorcraft import FOLD_EXTRA
from aero_pin.observers import FiniteTimeObserver, LinearDOB, NoObserver, ReducedObserver
from aero_pin.plants.multibody import MultibodyPlant
from aero_pin.plants.rigid import RigidExactPlant, RigidLumpedPlant, RigidPitchExactPlant
from aero_pin.plants.rotorcraft import StepInputs

ROTORCRAFT_PLANTS = (RigidLumpedPlant, RigidPitchExactPlant, RigidExactPlant, MultibodyPlant)
"""The plant classes this loop runs (exactly these)."""
OBSERVERS = (FiniteTimeObserver, ReducedObserver, LinearDOB)


@dataclass(frozen=True)
class RotorcraftParts:
    """What the kernels need from the law and the observer (as
    :class:`aero_pin.sim.compiled.CompiledParts`), plus the cascade's constants and the
    filter's initial state (3, N, 2)."""

    law_code: int
    law_params: np.ndarray
    cascade_constants: np.ndarray
    reference: np.ndarray
    obs_code: int
    obs_constants: np.ndarray
    obs_state: np.ndarray


def rotorcraft_parts(plant, law, observer, law_state, obs_state, dt_s: float):
    """The kernels' inputs if plant, law and observer all have compiled forms, else None."""
    if type(plant) not in ROTORCRAFT_PLANTS or type(law) is not CascadeLaw:
        return None
    if type(law.controller) not in KERNEL_CONTROLLERS or type(law.feedforward) is not FeedForward:
        return None
    n = law_state.ref.shape[0]
    if type(observer) in OBSERVERS:
        obs = (
            observer.kernel_code,
            observer.kernel_constants(dt_s),
            observer.pack_state(obs_state),
        )
    elif type(observer) is NoObserver:
        obs = (observer_kernels.NONE, np.zeros(1), np.zeros((n, 1, 6)))
    else:
        return None
    reference = np.stack((law_state.ref, law_state.ref_rate, law_state.ref_accel))
    return RotorcraftParts(
        law.controller.law_code,
        law_state.controller.packed,
        law._constants,
        np.ascontiguousarray(reference, dtype=float),
        *obs,
    )


def _constants(plant, parts: RotorcraftParts) -> tuple[np.ndarray, np.ndarray]:
    """The integer and float constants of the kernels (:mod:`aero_pin.kernels.rotorcraft_loop`)."""
    k = kernels
    robot, nominal = plant.robot, plant.nominal
    ints = np.zeros(k.ARM_Q + robot.n_arm, dtype=np.int64)
    ints[k.OBS_CODE], ints[k.LAW_CODE] = parts.obs_code, parts.law_code
    ints[k.FOLD] = plant._fold_mode
    ints[k.COM_IS_ORIGIN] = plant._com_is_origin
    rigid_offset = not isinstance(plant, MultibodyPlant) and not plant._airframe_com_is_origin
    ints[k.BASE_OFFSET] = rigid_offset
    ints[k.ARM_FROM_STATE] = isinstance(plant, MultibodyPlant)
    ints[k.N_ARM] = robot.n_arm
    ints[k.ARM_Q :] = robot.arm_q_idx if isinstance(plant, MultibodyPlant) else 0
    floats = np.zeros(k.FLOAT_CONSTANTS)
    floats[k.GRAVITY] = nominal.gravity_m_s2
    floats[k.MASS] = plant._mass
    floats[k.GAIN : k.GAIN + 6] = nominal.input_gain
    floats[k.GYRO : k.GYRO + 6] = nominal.gyro_coeff
    floats[k.COM : k.COM + 3] = plant._com_array
    if rigid_offset:
        floats[k.AIRFRAME_COM : k.AIRFRAME_COM + 3] = plant._airframe_com
    floats[k.T_MIN : k.T_MIN + 6] = np.broadcast_to(plant._thrust_min, (6,))
    floats[k.T_MAX : k.T_MAX + 6] = np.broadcast_to(plant._thrust_max, (6,))
    return ints, floats


class _Chunks:
    """The plant's time-only stage tables a chunk at a time, with stand-ins for the tables
    it does not have (healthy rotors, no additive terms, no torque)."""

    def __init__(self, plant, n_batch: int) -> None:
        self.tables = plant._time_tables()
        self.size = self.tables["arm"].chunk_steps
        if any(t is not None and t.chunk_steps != self.size for t in self.tables.values()):
            raise ValueError("the plant's stage tables have different chunk sizes")
        self.n_batch = n_batch
        self._healthy = np.ones((self.size, 3, 6))
        self._no_additive = np.zeros((self.size, 0, 1, 6))
        self._no_torque = np.zeros((self.size, 3))

    def at(self, k_first: int) -> dict[str, np.ndarray | None]:
        """The chunks starting at step ``k_first``: rho (C, 3, 6), additive (C, 3, M, 6),
        torque (C, 3), arm (C, 3, 3 n_arm), servo (C, 3, n_arm) or None."""
        tables = self.tables
        arm = tables["arm"].chunk(k_first)
        out = {"arm": arm, "servo": None}
        out["rho"] = self._healthy if tables["rho"] is None else tables["rho"].chunk(k_first)
        out["torque"] = (
            self._no_torque if tables["torque"] is None else tables["torque"].chunk(k_first)
        )
        if tables["servo"] is not None:
            out["servo"] = tables["servo"].chunk(k_first)
        if tables["additive"] is None:
            out["additive"] = self._no_additive
        else:
            additive = tables["additive"].chunk(k_first)
            additive = additive.reshape(additive.shape[:2] + (-1, 6))
            if additive.shape[2] not in (1, self.n_batch):
                raise DimensionError(
                    f"the additive accelerations have {additive.shape[2]} rows but the state "
                    f"has {self.n_batch} members; give one noise seed per member"
                )
            out["additive"] = additive
        return out


def run_rotorcraft(
    plant, parts: RotorcraftParts, state, target, timing, log, check, check_every: int
) -> tuple[str, int]:
    """Run the loop; returns ``(status, samples logged)``.

    Args:
        plant: a plant of :data:`ROTORCRAFT_PLANTS`. parts: from :func:`rotorcraft_parts`.
        state: the initial ``(Q, V)``. target: set-points (N, 6).
        timing: the loop timing. log: the loop's preallocated log (its ``extra`` signals
            are added here). check: ``check(x1, x2, t_s)`` -> "" inside the envelope, else
            the reason. check_every: samples between two checks (after the step of every
            sample k with ``k % check_every == 0``, as the Python loop).
    """
    Q = np.array(state[0], dtype=float)
    V = np.array(state[1], dtype=float)
    n_batch, nv = V.shape
    dt, n, every = timing.dt_s, timing.n_steps, timing.log_every
    ints, floats = _constants(plant, parts)
    n_arm = plant.robot.n_arm
    extra_log = np.empty((log.buffer.shape[0], n_batch, kernels.extra_width(n_arm)))
    for name, columns in kernels.extra_columns(n_arm).items():
        log.extra[name] = extra_log[:, :, columns]
    sig = np.zeros((kernels.SIGNALS, n_batch, 6))
    sig[kernels.TARGET] = target
    ref, poses = parts.reference.copy(), np.empty((n_batch, POSE_SIZE))
    thrust = np.empty((n_batch, 3, 6))
    wrench, extra = np.empty((n_batch, 3, nv)), np.empty((n_batch, 3, 6))
    a1 = np.empty((n_batch, nv))
    multibody = isinstance(plant, MultibodyPlant)
    point = np.empty((n_batch, 6)) if multibody else np.empty((0, 6))
    no_point_accel = np.empty((0, 3))
    inputs = StepInputs(0, thrust.transpose(1, 0, 2), None, None, wrench, None, None)
    if plant._additive is not None and plant._fold_mode == FOLD_EXTRA:
        inputs.extra = extra
    members = [partial(plant._stage_accel, inputs, b) for b in range(n_batch)]
    advance = plant._cf4.advance
    start, finish = kernels.period_start, kernels.period_log
    chunks = _Chunks(plant, n_batch)
    torque_rows = plant._torque_allocation
    status, count, k0 = "", 0, 0
    while k0 <= n and not status:
        tables = chunks.at(k0)
        rho, additive, torque, arm, servo = (
            tables[name] for name in ("rho", "additive", "torque", "arm", "servo")
        )
        for k in range(k0, min(n + 1, k0 + arm.shape[0])):
            i = k - k0
            if multibody:
                position, velocity = plant._position_point((Q, V))
                point[:, :3], point[:, 3:] = position, velocity
            row = k // every if k % every == 0 else -1
            start(
                k, i, row, ints, floats, Q, V, point, sig, ref, poses, parts.obs_constants,
                parts.obs_state, parts.law_params, parts.cascade_constants,
                plant._allocation_t, plant._inertia, rho, additive, torque, arm, thrust,
                wrench, extra, log.buffer, extra_log,
            )  # fmt: skip
            if k > 0 and (k - 1) % check_every == 0:
                interrupts.raise_if_received()
                status = check(sig[kernels.X1], sig[kernels.X2], k * dt)
                if status:
                    break
            count = k // every + 1
            inputs.k, inputs.effectiveness, inputs.arm = k, rho[i], arm[i]
            if servo is not None:
                inputs.servo = servo[i]
            for b in range(n_batch):
                a1[b] = members[b](0, Q[b], V[b])
            if row >= 0:
                point_accel = plant._position_point_accel((Q, V), a1)
                finish(
                    row, ints, floats, torque_rows, poses, V, a1, sig,
                    no_point_accel if point_accel is None else point_accel,
                    plant._arm_wrench((Q, V), inputs, a1), log.buffer, extra_log,
                )  # fmt: skip
            if k == n:
                break
            for b in range(n_batch):
                Q[b] = advance(Q[b], V[b], members[b], a1[b], V[b])
        k0 += arm.shape[0]
    return status or "ok", count
