"""The rotorcraft control period, written once: a compiled generator that pauses for Pinocchio.

Every rotorcraft period the library runs is this generator (:func:`run_chunk`), driven by a
plant's :class:`aero_pin.plants.period.PeriodRunner`: the compiled closed loop
(:mod:`aero_pin.sim.rotorcraft_driver`, a chunk of samples per generator, the cascade and
the observer inside) and a plant's public ``step`` / ``true_gamma`` / ``log_extra`` (one
period under a given command, law code :data:`GIVEN_COMMAND`). The generator
does all the work of a sample but the Pinocchio calls and the feed-forward:
:func:`sample_observe` (the measured channels and the drift f, the observer from the second
sample on) and :func:`sample_command` (the cascade, the period's applied thrusts and stage
wrenches, the sample's log row up to the true uncertainty), the
CF4 stage combinations and the multibody servo (:func:`_stage_accel`), the rigid-exact
reaction's RNEA inputs and stage wrench (:func:`_arm_inputs`, :func:`_stage_wrench`), and
:func:`sample_log` (the true lumped uncertainty and the arm wrench). It pauses, yielding an
event code, wherever the plant needs Pinocchio; the plant's own pause calls
(:meth:`aero_pin.plants.rotorcraft.RotorcraftPlant.pause_calls`) make them, write their
results into the arrays named below and the runner resumes it.

The tests keep a Python version of the period as the oracle (``tests/oracles/
rotorcraft_period.py``: the same kernels of :mod:`aero_pin.kernels.rotorcraft`,
:mod:`aero_pin.kernels.cascade`, :mod:`aero_pin.kernels.observers` and the same Pinocchio
calls, in the same order, driven from Python), and the two log the same bits. One
difference of order: the envelope check of sample k comes after its channels and observer
(the Python loop checks first); a sample that fails the check is not logged, so the logs
are the same.

Arrays:

* ``sig`` (:data:`SIGNALS`, N, 6): rows :data:`X1`, :data:`X2` (channels), :data:`F` (drift),
  :data:`GAMMA_HAT`, :data:`U` (the virtual input of the last sample, what the observer is
  told next), :data:`S` (sliding variables), :data:`TARGET` (set-points), :data:`W_FF` (the
  feed-forward of this sample) and :data:`ARM_WRENCH` (the logged arm wrench);
* ``command`` (N, n): the commanded thrusts of the n rotors [N];
* ``stage_cmd`` (N, 3, n): what the rotors make at the period's stage times before faults and
  limits [N] (the command, or the lagged rotors' thrust), and ``rotor_w`` (N, n) the lagged
  rotors' speeds [rad/s] (the vehicle plant's rotor state; unused without the lag);
* ``com``, ``vcom``, ``acom`` (N, 3), on the multibody plant (else no rows): the channel
  point's world position and velocity after each move, and its acceleration at the first
  stage of a logged sample, from the driver (for one member, Pinocchio's own ``com[0]``,
  ``vcom[0]``, ``acom[0]``, read in place);
* ``ref`` (3, N, 2): the attitude-reference filter's value, rate and acceleration;
* ``ic``, ``pc``: the plant's :class:`~aero_pin.plants.loop_model.RotorcraftModel` packed by
  :func:`pack_model`: integers (:data:`OBS_CODE` .. :data:`COL_AREF`, then from
  :data:`ARM_Q` the arm's q indices and its v indices) and floats (:data:`FLOAT_LAYOUT`);
* ``W`` (N, :data:`WORK_ROWS`, nv): each member's CF4 workspace
  (:mod:`aero_pin.kernels.lie_group`), then the rigid-exact stage wrench (:data:`TOTAL`);
* ``raw`` (N, nv): what the stage's ABA returned (for one member, Pinocchio's own output
  ``data.ddq``, read in place);
* ``minv`` (N, nv, nv), ``qs`` (N, nq): what Minv returned and the stage configuration
  (multibody), written by the driver (for one member, ``minv`` is Pinocchio's own
  ``data.Minv``, read in place);
* ``vf``, ``af``, ``qf``, ``rf``: the rigid-exact reaction's RNEA inputs and its result (the
  multibody plant's logged arm reaction's RNEA comes back in ``rf`` too; for one member, the
  RNEA's own output ``data.tau``);
* ``ring`` (L, N, 12): the true channels of the last L samples (the sensor's delay line; L =
  delay + 1);
* ``log`` (samples, N, 36): x, v (the truth), u, s, gamma_hat, gamma_true;
* ``log_extra`` (samples, N, m): the plant's and the cascade's logged signals
  (:mod:`aero_pin.plants.signals`), at the columns ``ic`` gives.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from aero_pin.kernels import lie_group
from aero_pin.kernels.air import (
    add_base_force,
    body_drag,
    body_to_world,
    ground_extra,
    ground_gain,
    rotor_drag,
    rotor_height,
    wind_in_body,
)
from aero_pin.kernels.borrowed import borrowed
from aero_pin.kernels.cascade import MODEL_ON, VEHICLE, cascade_into, told_into
from aero_pin.kernels.lie_group import ACC, V_NEXT, VEL, stage
from aero_pin.kernels.observers import observer_into
from aero_pin.kernels.paper_loop import drift_batch
from aero_pin.kernels.rotor_lag import rotor_stages_batch
from aero_pin.kernels.rotorcraft import (
    MULTIBODY,
    RIGID,
    RIGID_EXACT,
    base_position_batch,
    channels_batch,
    prepare_batch,
    reaction_from_rnea,
    servo_accel,
    true_gamma_batch,
    twist_at_base,
)

X1, X2, F, GAMMA_HAT, U, S, TARGET, W_FF, ARM_WRENCH, MX1, MX2, TOLD = range(12)
SIGNALS = 12

(OBS_CODE, LAW_CODE, FOLD, COM_IS_ORIGIN, BASE_OFFSET, ARM_FROM_STATE, N_ARM, KIND) = range(8)
(HAS_EXTRA, CLOSED_FORM, COM_OFFSET, HAS_FF, FF_ON, N_ROTORS) = range(8, 14)
(COL_BASE, COL_QUAT, COL_Q_ARM, COL_THRUST, COL_RHO, COL_WRENCH, COL_AREF) = range(14, 21)
(ROTOR_LAG, COL_THRUST_CMD) = range(21, 23)
(SENSING, SENSE_DELAY, SENSE_EVERY, MEAS, COL_MEAS, AERO, COL_Q_REF, COL_TAU) = range(23, 31)
(BODY_DRAG, ROTOR_DRAG, GROUND_EFFECT) = range(31, 34)
ARM_Q = 34
"""Integer constants: the observer's and the law's codes, the fold mode, whether the channel
point is the base origin, whether the logged base position is ``Q - R c_airframe`` (rigid
bodies with an offset CoM), whether the logged arm angles come from the state (else from the
scripted motion), the number of arm joints, the plant's :data:`KIND`, whether the multibody
servo adds base accelerations and solves in closed form, whether the arm reaction's airframe
CoM is off its base-link origin, whether the law has a feed-forward and (written by the
driver at each :data:`FEEDFORWARD` pause) whether it returned one, the number of rotors, the
first column in ``log_extra`` of each logged signal (the base position and attitude, the arm
angles, the rotor thrusts and effectiveness, the arm wrench, the attitude reference: the
schema :mod:`aero_pin.plants.signals`); whether the rotors lag their command (the vehicle
plant's rotor dynamics) and the column of the commanded thrusts; whether the parts see a
measured state (the vehicle plant's sensing), its delay and interval in samples, the ``sig``
row of the measured positions (:data:`MX1`, or :data:`X1` itself without sensing; the rates
the next row) and the measured channels' log column; whether the air acts on the vehicle
(the vehicle plant's ``[aero]``: any of the three forces next), the columns of the arm's
reference angles and its servo's torques; whether the body drags, the rotors drag and the
ground lifts the rotors; from :data:`ARM_Q` the arm's q indices (n_arm), then its v indices
(n_arm)."""

GIVEN_COMMAND = -1
"""The law code of a period whose commanded thrusts are given in ``command`` (no cascade
runs, and the cascade's attitude reference is not logged)."""

CF4_CONSTANTS = lie_group.CONSTANTS

FLOAT_LAYOUT = (
    ("gravity_m_s2", 1),
    ("mass_kg", 1),
    ("servo_kp", 1),
    ("servo_kd", 1),
    ("servo_torque_max_n_m", 1),
    ("servo_speed_max_rad_s", 1),
    ("input_gain", 6),
    ("gyro_coeff", 6),
    ("channel_point_m", 3),
    ("base_offset_m", 3),
    ("cf4_constants", CF4_CONSTANTS),
    ("twist_to_base", 36),
    ("reaction_to_com", 36),
    ("rotor_tau_up_s", 1),
    ("rotor_tau_down_s", 1),
    ("rotor_slew_rad_s2", 1),
    ("body_drag_coeff", 3),
    ("rotor_drag_coeff", 1),
    ("ground_height_m", 1),
    ("thrust_min_n", -1),
    ("thrust_max_n", -1),
    ("rotor_thrust_coeff", -1),
    ("rotor_speed_min_rad_s", -1),
    ("rotor_speed_max_rad_s", -1),
    ("rotor_radius_m", -1),
    ("rotor_position_m", -3),
    ("rotor_axis", -3),
)
"""``pc``: the float fields of :class:`aero_pin.plants.loop_model.RotorcraftModel` the
kernels read, in order, with their widths (-k: k per rotor, last; a field the plant does
not have is zeros): gravity [m/s^2], the rigid body's mass [kg], the servo's k_p [1/s^2],
k_d [1/s] and torque limit [N m] (0: none), the nominal input gains and Euler coefficients,
the channel point and the rigid body's base offset in the base frame [m], the CF4
constants, the rigid-exact twist map and the arm reaction's wrench map (6 x 6 each,
row-major), the rotor lag's time constants up and down [s] and slew limit [rad/s^2] (0:
none), the body drag coefficients per body axis [N s^2/m^2], the rotor drag coefficient
[N s^2/m], the ground plane's height [m], the rotor limits [N], the rotors' thrust
coefficients [N s^2/rad^2] (the lagged rotors', or the rotor drag's), speed limits [rad/s]
and radii [m], and their centres [m] and thrust axes in the base frame (3 each, row-major)."""


def _float_slices(n_rotors: int) -> dict[str, slice]:
    """Each field of :data:`FLOAT_LAYOUT` in ``pc`` for ``n_rotors`` rotors."""
    out, start = {}, 0
    for name, width in FLOAT_LAYOUT:
        width = -width * n_rotors if width < 0 else width
        out[name] = slice(start, start + width)
        start += width
    return out


_OFFSETS = {name: where.start for name, where in _float_slices(0).items()}
GRAVITY, MASS = _OFFSETS["gravity_m_s2"], _OFFSETS["mass_kg"]
KP, KD, TAU_MAX = _OFFSETS["servo_kp"], _OFFSETS["servo_kd"], _OFFSETS["servo_torque_max_n_m"]
SPEED_MAX = _OFFSETS["servo_speed_max_rad_s"]
GAIN, GYRO = _OFFSETS["input_gain"], _OFFSETS["gyro_coeff"]
COM, AIRFRAME_COM = _OFFSETS["channel_point_m"], _OFFSETS["base_offset_m"]
C4, TO_BASE = _OFFSETS["cf4_constants"], _OFFSETS["twist_to_base"]
TO_COM = _OFFSETS["reaction_to_com"]
TAU_UP, TAU_DOWN = _OFFSETS["rotor_tau_up_s"], _OFFSETS["rotor_tau_down_s"]
SLEW, DRAG = _OFFSETS["rotor_slew_rad_s2"], _OFFSETS["body_drag_coeff"]
ROTOR_DRAG_C, GROUND = _OFFSETS["rotor_drag_coeff"], _OFFSETS["ground_height_m"]
LIMITS = _OFFSETS["thrust_min_n"]
"""Offsets into ``pc`` (:data:`FLOAT_LAYOUT`); from LIMITS the per-rotor fields: the minimum
and maximum thrusts, the thrust coefficients, the minimum and maximum speeds, the radii (n
each), the centres and the axes (3 n each)."""
_PER_ROTOR = dict(
    zip(
        [name for name, width in FLOAT_LAYOUT if width < 0],
        np.cumsum([0] + [-width for _, width in FLOAT_LAYOUT if width < 0]).tolist(),
        strict=False,
    )
)
KF_AT, RADIUS_AT = _PER_ROTOR["rotor_thrust_coeff"], _PER_ROTOR["rotor_radius_m"]
POSITION_AT, AXIS_AT = _PER_ROTOR["rotor_position_m"], _PER_ROTOR["rotor_axis"]
"""Where each per-rotor field starts in ``pc``, in rotors from LIMITS: at ``LIMITS + AT n``."""


def float_count(n_rotors: int) -> int:
    """The length of ``pc`` for ``n_rotors`` rotors."""
    return _float_slices(n_rotors)[FLOAT_LAYOUT[-1][0]].stop


def pack_model(
    model, columns: dict[str, slice], obs_code: int, law_code: int, has_ff: bool
) -> tuple[np.ndarray, np.ndarray]:
    """``(ic, pc)``: a :class:`aero_pin.plants.loop_model.RotorcraftModel`, the log's layout
    and the codes of the law and the observer as the kernels read them (:data:`FLOAT_LAYOUT`
    and the integer constants :data:`OBS_CODE` .. :data:`ARM_Q`).

    Args:
        model: the plant's loop model. columns: each logged signal's columns in
            ``log_extra`` (:func:`aero_pin.plants.signals.columns`). obs_code, law_code: the
            observer's and the channel law's kernel codes. has_ff: the law has a
            feed-forward to call at every sample.
    """
    n_arm, n_rotors = model.n_arm, model.n_rotors
    ic = np.zeros(ARM_Q + 2 * n_arm, dtype=np.int64)
    ic[OBS_CODE], ic[LAW_CODE] = obs_code, law_code
    ic[FOLD] = model.fold_mode
    ic[COM_IS_ORIGIN] = model.channel_point_is_origin
    ic[BASE_OFFSET] = model.base_offset_m is not None
    ic[ARM_FROM_STATE] = model.arm_from_state
    ic[N_ARM] = n_arm
    ic[KIND] = model.kind
    ic[HAS_EXTRA] = model.has_extra
    ic[CLOSED_FORM] = model.servo_closed_form
    ic[COM_OFFSET] = model.reaction is not None and model.reaction.has_offset
    ic[HAS_FF] = has_ff  # ic[FF_ON]: the driver's, at each FEEDFORWARD pause
    ic[N_ROTORS] = n_rotors
    ic[COL_BASE] = columns["base_position_m"].start
    ic[COL_QUAT] = columns["base_quaternion_xyzw"].start
    ic[COL_Q_ARM] = columns["q_arm_rad"].start
    ic[COL_THRUST] = columns["rotor_thrust_n"].start
    ic[COL_RHO] = columns["rotor_effectiveness"].start
    ic[COL_WRENCH] = columns["arm_wrench_body"].start
    ic[COL_AREF] = columns["attitude_reference_rad"].start
    ic[ROTOR_LAG] = model.rotor_lag
    ic[COL_THRUST_CMD] = columns["rotor_thrust_cmd_n"].start
    ic[SENSING] = model.sensing
    ic[SENSE_DELAY], ic[SENSE_EVERY] = model.sense_delay_steps, model.sense_every_steps
    ic[MEAS] = MX1 if model.sensing else X1
    ic[COL_MEAS] = columns["measured_channels"].start
    ic[AERO] = model.body_drag or model.rotor_drag or model.ground_effect
    ic[BODY_DRAG], ic[ROTOR_DRAG] = model.body_drag, model.rotor_drag
    ic[GROUND_EFFECT] = model.ground_effect
    ic[COL_Q_REF] = columns["q_arm_ref_rad"].start
    ic[COL_TAU] = columns["arm_torque_n_m"].start
    ic[ARM_Q : ARM_Q + n_arm] = model.arm_q_idx
    ic[ARM_Q + n_arm :] = model.arm_v_idx
    pc = np.zeros(float_count(n_rotors))
    for name, where in _float_slices(n_rotors).items():
        value = getattr(model, name)
        if value is not None:
            pc[where] = np.ravel(value)
    return ic, pc


TOTAL = lie_group.ROWS
WORK_ROWS = lie_group.ROWS + 1
"""The loop's row of a member's workspace ``W`` after the CF4 ones: the rigid-exact stage
wrench the stage's ABA is given (:data:`TOTAL`)."""


@njit(cache=True, inline="always")
def sample_observe(
    k, i, row, ic, pc, Q, V, sig, com, vcom, ref, poses, obs_c, obs_state, ring, sensor, log_extra,
    told_row,
):  # fmt: skip
    """Sample ``k`` up to the control law: the true channels into ``sig`` (and, with sensing,
    the measured ones: the true ones of ``ring`` ``delay`` samples back, plus the sensor row
    ``sensor[i]``, held between sensor samples), the drift f of the measured rates, the
    poses, the observer's estimate (from the second sample on) and, when the sample is
    logged (``row >= 0``), the attitude reference the law will use.

    Args:
        k: the sample. row: its log row, or -1 when it is not logged.
        Q, V: the state (N, nq), (N, nv); on the multibody plant, ``com`` and ``vcom`` hold
            the channel point's world position and velocity (the point moves on the
            airframe).
        poses: out, (N, 13). obs_c, obs_state: the observer's constants and packed state.
        told_row: the ``sig`` row of the input the observer is told (:data:`U`, or
            :data:`TOLD` when the cascade models its vehicle).
    """
    n = Q.shape[0]
    x1, x2, f, gamma_hat = sig[X1], sig[X2], sig[F], sig[GAMMA_HAT]
    channels_batch(Q, V, pc[COM : COM + 3], ic[COM_IS_ORIGIN] != 0, poses, x1, x2)
    if ic[KIND] == MULTIBODY:
        for b in range(n):
            for j in range(3):
                x1[b, j] = com[b, j]
                x2[b, j] = vcom[b, j]
    if ic[SENSING] != 0:
        _measure(k, i, ic, sig, ring, sensor)
    x2 = sig[ic[MEAS] + 1]  # what the parts see from here on
    drift_batch(pc[GYRO : GYRO + 6], pc[GRAVITY], x2, f)
    if k > 0:
        gain = pc[GAIN : GAIN + 6]
        observer_into(ic[OBS_CODE], obs_c, obs_state, x2, sig[told_row], f, gain, gamma_hat)
    if row >= 0 and ic[LAW_CODE] != GIVEN_COMMAND:
        aref = ic[COL_AREF]
        for b in range(n):
            log_extra[row, b, aref] = ref[0, b, 0]
            log_extra[row, b, aref + 1] = ref[0, b, 1]
            log_extra[row, b, aref + 2] = sig[TARGET, b, 5]


@njit(cache=True, inline="always")
def _measure(k, i, ic, sig, ring, sensor):
    """The sensor: the true channels of sample k into ``ring`` (slot k mod its length), and
    at a sensor sample the measured channels ``sig[MX1], sig[MX2]``: the true ones of sample
    ``max(k - delay, 0)`` plus ``sensor[i]`` (one row, or one per member); held otherwise."""
    slots = ring.shape[0]
    slot = k % slots
    for b in range(ring.shape[1]):
        for c in range(6):
            ring[slot, b, c] = sig[X1, b, c]
            ring[slot, b, 6 + c] = sig[X2, b, c]
    if k % ic[SENSE_EVERY] != 0:
        return
    source = max(k - ic[SENSE_DELAY], 0) % slots
    for b in range(ring.shape[1]):
        m = b if sensor.shape[1] > 1 else 0
        for c in range(6):
            sig[MX1, b, c] = ring[source, b, c] + sensor[i, m, c]
            sig[MX2, b, c] = ring[source, b, 6 + c] + sensor[i, m, 6 + c]


@njit(cache=True, inline="always")
def sample_command(
    k, i, row, ic, pc, Q, sig, command, ref, poses, law_p, cascade_c, allocation_t, inertia, rho,
    additive, torque, arm, has_w, stage_cmd, rotor_w, thrust, wrench, extra, log, log_extra,
    models_vehicle, told, known_rho,
):  # fmt: skip
    """The control law of a sample (after :func:`sample_observe`): the cascade (with the
    feed-forward in ``sig[W_FF]`` when ``has_w``), the period's applied thrusts and stage
    wrenches, and the log row up to the true uncertainty.

    Args:
        i: the sample's row in the time-only chunks ``rho`` (C, 3, n), ``additive``
            (C, 3, M, 6), ``torque`` (C, 3) and ``arm`` (C, 3, 3 n_arm). row: its log row,
            or -1.
        law_p, cascade_c: the law's parameter block and the cascade's constants.
        command: out, the commanded thrusts (N, n) [N].
        stage_cmd: out, what the rotors make per stage before faults and limits (N, 3, n)
            [N]: the command, or with the rotor lag the lagged rotors' thrust.
        rotor_w: the lagged rotors' speeds (N, n) [rad/s], advanced to the period's end.
        allocation_t, inertia: the plant's thrust-to-force map (n, nv) and rigid inertia.
        thrust, wrench, extra: out, as :func:`aero_pin.kernels.rotorcraft.prepare_batch`.
        models_vehicle, told: whether the cascade models its vehicle, and its told-input
            record (:func:`aero_pin.kernels.cascade.told_into`, into ``sig[TOLD]``).
        known_rho: the rotors' effectiveness the cascade's allocation knows (C, n), row i.
    """
    x1, x2, n_rotors = sig[ic[MEAS]], sig[ic[MEAS] + 1], ic[N_ROTORS]
    if ic[LAW_CODE] != GIVEN_COMMAND:
        cascade_into(
            ic[LAW_CODE], law_p, cascade_c, has_w, sig[W_FF] if has_w else x1, x1, x2,
            sig[TARGET], ref[0], ref[1], ref[2], sig[F], pc[GAIN : GAIN + 6], sig[GAMMA_HAT],
            command, sig[U], sig[S], known_rho[i],
        )  # fmt: skip
        if models_vehicle:
            told_into(
                cascade_c, k, has_w, sig[W_FF] if has_w else x1, x1, command, told, sig[TOLD],
                known_rho[i],
            )  # fmt: skip
    if ic[ROTOR_LAG] != 0:
        n_r = ic[N_ROTORS]
        per_rotor = LIMITS + 2 * n_r
        rotor_stages_batch(
            command, rotor_w, pc[per_rotor : per_rotor + n_r],
            pc[per_rotor + n_r : per_rotor + 2 * n_r],
            pc[per_rotor + 2 * n_r : per_rotor + 3 * n_r], pc[TAU_UP], pc[TAU_DOWN], pc[SLEW],
            pc[C4], stage_cmd,
        )  # fmt: skip
    else:
        for b in range(command.shape[0]):
            for s in range(3):
                for r in range(command.shape[1]):
                    stage_cmd[b, s, r] = command[b, r]
    prepare_batch(
        stage_cmd,
        rho[i],
        pc[LIMITS : LIMITS + n_rotors],
        pc[LIMITS + n_rotors : LIMITS + 2 * n_rotors],
        allocation_t,
        additive[i],
        poses,
        pc[COM : COM + 3],
        ic[COM_IS_ORIGIN] != 0,
        ic[FOLD],
        pc[MASS],
        inertia,
        torque[i],
        thrust,
        wrench,
        extra,
    )
    if row >= 0:
        _log_start(i, row, ic, pc, Q, sig, poses, rho, arm, command, thrust, log, log_extra)


@njit(cache=True, inline="always")
def _log_start(i, row, ic, pc, Q, sig, poses, rho, arm, command, thrust, log, log_extra):
    """The log row of a sample but for the true uncertainty and the arm wrench."""
    n, n_arm = Q.shape[0], ic[N_ARM]
    for b in range(n):
        for c in range(6):
            log[row, b, c] = sig[X1, b, c]
            log[row, b, 6 + c] = sig[X2, b, c]
            log[row, b, 12 + c] = sig[U, b, c]
            log[row, b, 18 + c] = sig[S, b, c]
            log[row, b, 24 + c] = sig[GAMMA_HAT, b, c]
    base = np.empty((n, 3))
    if ic[BASE_OFFSET] != 0:
        base_position_batch(Q, poses, pc[AIRFRAME_COM : AIRFRAME_COM + 3], base)
    else:
        base[:] = Q[:, :3]
    rotor, rho_at, cmd_at = ic[COL_THRUST], ic[COL_RHO], ic[COL_THRUST_CMD]
    seen, meas_at = ic[MEAS], ic[COL_MEAS]
    for b in range(n):
        for c in range(3):
            log_extra[row, b, ic[COL_BASE] + c] = base[b, c]
        for c in range(4):
            log_extra[row, b, ic[COL_QUAT] + c] = Q[b, 3 + c]
        for j in range(n_arm):
            if ic[ARM_FROM_STATE] != 0:
                log_extra[row, b, ic[COL_Q_ARM] + j] = Q[b, ic[ARM_Q + j]]
            else:
                log_extra[row, b, ic[COL_Q_ARM] + j] = arm[i, 0, j]
            log_extra[row, b, ic[COL_Q_REF] + j] = arm[i, 0, j]
        for c in range(ic[N_ROTORS]):
            log_extra[row, b, rotor + c] = thrust[b, 0, c]
            log_extra[row, b, cmd_at + c] = command[b, c]
            log_extra[row, b, rho_at + c] = rho[i, 0, c]
        if ic[GROUND_EFFECT] != 0:
            _log_ground_thrust(row, b, ic, pc, Q[b], thrust[b, 0], log_extra)
        for c in range(6):
            log_extra[row, b, meas_at + c] = sig[seen, b, c]
            log_extra[row, b, meas_at + 6 + c] = sig[seen + 1, b, c]


@njit(cache=True, inline="always")
def _log_ground_thrust(row, b, ic, pc, q, thrust, log_extra):
    """The logged thrusts of member ``b`` with the ground effect's gain at the sample's
    configuration ``q`` (what the rotors make: :func:`aero_pin.kernels.air.ground_gain`)."""
    n = ic[N_ROTORS]
    r = np.empty((3, 3))
    body_to_world(q, r)
    positions = pc[LIMITS + POSITION_AT * n : LIMITS + (POSITION_AT + 3) * n]
    radius = pc[LIMITS + RADIUS_AT * n : LIMITS + (RADIUS_AT + 1) * n]
    for c in range(n):
        height = rotor_height(q, r, positions[3 * c : 3 * c + 3], pc[GROUND])
        log_extra[row, b, ic[COL_THRUST] + c] = thrust[c] * ground_gain(height / radius[c])


@njit(cache=True, inline="always")
def sample_log(
    i, row, ic, pc, input_rows, torque, poses, V, W, rf, sig, command, acom, arm_tau, log,
    log_extra,
):  # fmt: skip
    """The true lumped uncertainty and the arm wrench of a logged sample into its row
    (module docstring), after the first stage.

    Args:
        input_rows: the plant's thrusts -> (U_z, body torques) (4, n). torque: the time-only
            torque chunk (the lumped arm term). poses: from :func:`sample_observe`. V:
            velocities (N, nv). W: the workspaces, with the first-stage accelerations.
        rf: on the multibody plant, the arm reaction's RNEA at the first stage (N, nv), and
            ``acom`` the channel point's world acceleration (else ``acom`` has no rows).
    """
    n, kind = V.shape[0], ic[KIND]
    a1 = np.empty(V.shape)
    for b in range(n):
        a1[b] = W[b, ACC]
    arm_wrench = sig[ARM_WRENCH]
    if kind == RIGID:
        for b in range(n):
            arm_wrench[b, :] = 0.0
            arm_wrench[b, 4] = torque[i, 0]
    elif kind == MULTIBODY:
        to_com = pc[TO_COM : TO_COM + 36].reshape(6, 6)
        for b in range(n):
            reaction_from_rnea(to_com, ic[COM_OFFSET] != 0, rf[b], arm_wrench[b])
    gamma = np.empty((n, 6))
    true_gamma_batch(
        poses,
        V,
        a1,
        command,
        input_rows,
        pc[GAIN : GAIN + 6],
        pc[GYRO : GYRO + 6],
        pc[GRAVITY],
        pc[COM : COM + 3],
        ic[COM_IS_ORIGIN] != 0,
        acom,
        gamma,
    )
    wrench_at, tau_at = ic[COL_WRENCH], ic[COL_TAU]
    for b in range(n):
        for c in range(6):
            log[row, b, 30 + c] = gamma[b, c]
            log_extra[row, b, wrench_at + c] = arm_wrench[b, c]
        for j in range(ic[N_ARM]):  # the first stage's servo torques (zero on a rigid body)
            log_extra[row, b, tau_at + j] = arm_tau[b, j] if kind == MULTIBODY else 0.0


LOG, MOVE, CHECK, FEEDFORWARD, RNEA = 4, 5, 6, 7, 8
"""What :func:`run_chunk` pauses for (besides 0 .. 3, stage s's Pinocchio calls): the
multibody logged sample's calls, the configuration's final move, the envelope check, the
law's feed-forward (into ``sig[W_FF]``, with ``ic[FF_ON]`` 1, or ``ic[FF_ON]`` 0 for none),
and (RNEA + s) stage s's RNEA."""

STAGE_TIME = (0, 1, 1, 2)
"""The time-table index (t, t + h/2, t + h) of each CF4 stage."""


@njit(cache=True, inline="always")
def _air_accel(b, i, tj, ic, pc, q, v, wind, stage_cmd, thrust, a0, minv, out):
    """``out = a0 + Minv[:, :6] tau``: member ``b``'s stage acceleration with the air's
    generalised force on the base (:mod:`aero_pin.kernels.air`): the body drag, the rotor
    drag and the ground effect that are on, in the wind of stage time ``tj`` (one row, or one
    per member). The rotor drag's speeds are the lagged rotors' ``sqrt(T / k_f)`` of their
    stage thrust, or, on ideal rotors, of the command within the thrust limits."""
    n = ic[N_ROTORS]
    r = np.empty((3, 3))
    body_to_world(q, r)
    air = np.empty(3)
    wind_in_body(r, wind[i, tj, b if wind.shape[2] > 1 else 0], air)
    tau = np.zeros(6)
    if ic[BODY_DRAG] != 0:
        body_drag(v, pc[COM : COM + 3], pc[DRAG : DRAG + 3], air, tau)
    positions = pc[LIMITS + POSITION_AT * n : LIMITS + (POSITION_AT + 3) * n]
    axes = pc[LIMITS + AXIS_AT * n : LIMITS + (AXIS_AT + 3) * n]
    if ic[ROTOR_DRAG] != 0:
        kf = pc[LIMITS + KF_AT * n : LIMITS + (KF_AT + 1) * n]
        speeds = np.empty(n)
        for c in range(n):
            made = stage_cmd[b, tj, c]
            if ic[ROTOR_LAG] == 0:
                made = min(max(made, pc[LIMITS + c]), pc[LIMITS + n + c])
            speeds[c] = np.sqrt(max(made, 0.0) / kf[c])
        rotor_drag(v, positions, axes, pc[ROTOR_DRAG_C], speeds, air, tau)
    if ic[GROUND_EFFECT] != 0:
        radius = pc[LIMITS + RADIUS_AT * n : LIMITS + (RADIUS_AT + 1) * n]
        ground_extra(q, r, positions, axes, radius, pc[GROUND], thrust[b, tj], tau)
    add_base_force(a0, minv, tau, out)


@njit(cache=True, inline="always")
def _stage_accel(
    s, i, ic, pc, Q, V, W, raw, minv, qs, servo, extra, wind, stage_cmd, thrust, arm_tau
):
    """The acceleration of stage ``s`` of each member from what Pinocchio returned into
    ``raw`` (and ``minv``), stored by :func:`aero_pin.kernels.lie_group.stage`; on the
    multibody plant with ``[aero]``, the air's force in the stage's ``wind`` first
    (:func:`_air_accel`)."""
    tj = STAGE_TIME[s]
    n_arm = ic[N_ARM]
    arm_q = ic[ARM_Q : ARM_Q + n_arm]
    arm_v = ic[ARM_Q + n_arm : ARM_Q + 2 * n_arm]
    c4 = pc[C4 : C4 + CF4_CONSTANTS]
    for b in range(Q.shape[0]):
        if ic[KIND] == MULTIBODY:
            q = Q[b] if s == 0 else qs[b]
            v = V[b] if s == 0 else W[b, VEL + s]
            if ic[AERO] != 0:  # the air first, into the row (servo_accel reads a0[i] first)
                _air_accel(
                    b, i, tj, ic, pc, q, v, wind, stage_cmd, thrust, raw[b], minv[b],
                    W[b, ACC + s],
                )  # fmt: skip
                a0 = W[b, ACC + s]
            else:
                a0 = raw[b]
            servo_accel(
                a0, minv[b], q, v, servo[i, tj], arm_q, arm_v, pc[KP], pc[KD],
                extra[b, tj], ic[HAS_EXTRA] != 0, ic[CLOSED_FORM] != 0, pc[TAU_MAX],
                pc[SPEED_MAX], arm_tau[b], W[b, ACC + s],
            )  # fmt: skip
            stage(s, c4, V[b], W[b, ACC + s], W[b])  # the row is already in place
        else:
            stage(s, c4, V[b], raw[b], W[b])
        if s == 3:
            V[b, :] = W[b, V_NEXT]


@njit(cache=True, inline="always")
def _arm_inputs(s, i, ic, pc, V, W, arm, vf, af, qf):
    """The rigid-exact arm reaction's RNEA inputs for stage ``s``: the airframe twist at the
    base-link origin and the scripted arm ``(q, v, a)`` at the stage's time."""
    tj = STAGE_TIME[s]
    n_arm = ic[N_ARM]
    to_base = pc[TO_BASE : TO_BASE + 36].reshape(6, 6)
    for b in range(V.shape[0]):
        v = V[b] if s == 0 else W[b, VEL + s]
        twist_at_base(to_base, ic[COM_OFFSET] != 0, v, vf[b])
        for j in range(n_arm):
            qf[b, ic[ARM_Q + j]] = arm[i, tj, j]
            vf[b, ic[ARM_Q + n_arm + j]] = arm[i, tj, n_arm + j]
            af[b, ic[ARM_Q + n_arm + j]] = arm[i, tj, 2 * n_arm + j]


@njit(cache=True, inline="always")
def _stage_wrench(s, ic, pc, wrench, rf, W, sig):
    """The rigid-exact stage wrench ``W[b, TOTAL]``: the rotors' plus the arm's reaction
    (from the RNEA's free-flyer force ``rf``); the first stage's reaction is also the logged
    arm wrench ``sig[ARM_WRENCH]``."""
    tj = STAGE_TIME[s]
    reaction = np.empty(6)
    to_com = pc[TO_COM : TO_COM + 36].reshape(6, 6)
    for b in range(wrench.shape[0]):
        reaction_from_rnea(to_com, ic[COM_OFFSET] != 0, rf[b], reaction)
        for c in range(6):
            W[b, TOTAL, c] = wrench[b, tj, c] + reaction[c]
        if s == 0:
            for c in range(6):
                sig[ARM_WRENCH, b, c] = reaction[c]


class LoopConstants(NamedTuple):
    """What stays fixed over a run: the plant's packed model (``ic``, ``pc``:
    :func:`pack_model`), the observer's and the cascade's constants, the plant's
    thrust-to-force map (n, nv), the rigid body's inertia (3, 3) and the thrusts -> (U_z,
    torques) rows (4, n)."""

    ic: np.ndarray
    pc: np.ndarray
    obs_c: np.ndarray
    cascade_c: np.ndarray
    allocation_t: np.ndarray
    inertia: np.ndarray
    input_rows: np.ndarray


class LoopData(NamedTuple):
    """The data record (after MuJoCo's mjData): the state, the signals, the work buffers the
    Pinocchio calls write and read, and the logs, each with the batch as its leading axis
    (the module docstring names each)."""

    Q: np.ndarray
    V: np.ndarray
    sig: np.ndarray
    command: np.ndarray
    ref: np.ndarray
    poses: np.ndarray
    obs_state: np.ndarray
    law_p: np.ndarray
    told: np.ndarray
    stage_cmd: np.ndarray
    rotor_w: np.ndarray
    thrust: np.ndarray
    wrench: np.ndarray
    extra: np.ndarray
    W: np.ndarray
    raw: np.ndarray
    minv: np.ndarray
    qs: np.ndarray
    vf: np.ndarray
    af: np.ndarray
    qf: np.ndarray
    rf: np.ndarray
    com: np.ndarray
    vcom: np.ndarray
    acom: np.ndarray
    ring: np.ndarray
    arm_tau: np.ndarray
    log: np.ndarray
    log_extra: np.ndarray


class LoopChunk(NamedTuple):
    """The time-only stage tables of one chunk of samples: effectiveness ``rho`` (C, 3, n),
        ``additive`` (C, 3, M, 6), the rigid body's ``torque`` (C, 3), the scripted ``arm``
        (C, 3, 3 n_arm), the ``servo`` reference (C, 3, n_arm), the ``sensor`` noise and bias of
        each sample (C, M, 12) and the ``wind`` at the stage times (C, 3, M, 3) [m/s], world frame
    (M = 1: one wind for every member; else one per member, the turbulence's)."""

    rho: np.ndarray
    additive: np.ndarray
    torque: np.ndarray
    arm: np.ndarray
    servo: np.ndarray
    sensor: np.ndarray
    wind: np.ndarray
    known_rho: np.ndarray
    """The rotors' effectiveness the cascade's fault-aware allocation knows at each sample
    (C, n) (:class:`aero_pin.control.fault_detection.KnownEffectiveness`; ones without it)."""


@njit(cache=True)
def run_chunk(k_first, k_stop, n, every, first_row, check_every, constants, data, chunk):
    """Samples ``k_first .. k_stop - 1`` of the loop, as a generator that pauses wherever the
    plant needs Pinocchio (:mod:`aero_pin.sim.rotorcraft_driver` makes those calls and resumes
    it). Per sample it pauses after:

    1. :func:`sample_observe`: for the envelope check (:data:`CHECK`) when it is due, and for
       the law's feed-forward (:data:`FEEDFORWARD`) when it has one;
    2. :func:`sample_command` (and, rigid-exact, the first stage's RNEA inputs): for the
       first stage's Pinocchio calls (0);
    3. the first stage's acceleration and CF4 combination: on the multibody plant, for the
       logged sample's Pinocchio calls (:data:`LOG`); then, unless ``k == n`` (where the
       generator logs and ends), for the second stage's calls (1);
    4. and 5. the second and the third stage: for the next stage's calls (2, 3);
    6. the fourth stage (the velocity is then ``V``): for the configuration's final move
       (:data:`MOVE`).

    An unlogged last sample ``k == n`` ends after :func:`sample_command`. Rigid-exact pauses
    once more inside every stage (:data:`RNEA` + s), between the RNEA (its inputs made here
    into ``vf``, ``af``, ``qf``; its result read from ``rf``) and the ABA on the wrench
    ``W[b, TOTAL]``. Pinocchio's results come back in ``raw`` (ABA), ``minv`` (Minv),
    ``qs`` (the stage configuration, multibody) and, at :data:`LOG`, ``rf`` (the arm
    reaction's RNEA) and ``acom``; after :data:`MOVE`, the point in ``com``, ``vcom``.

    Every array of the three records stays live across every pause; the generator works on
    borrowed views of them (:mod:`aero_pin.kernels.borrowed`), so a pause counts no
    references (docs/design.md 4.11).

    Args:
        k_first, k_stop: the samples. n: the run's last sample. every: the log's decimation
            (0: nothing is logged). first_row: the log row of sample k is
            ``k // every - first_row`` (the buffers may start at a later row).
        check_every: samples between two envelope checks.
        constants: :class:`LoopConstants`. data: :class:`LoopData`. chunk: :class:`LoopChunk`
            (its rows are samples ``k_first ..``).
    """
    ic, pc, obs_c, cascade_c, allocation_t, inertia, input_rows = borrowed(constants)
    (
        Q, V, sig, command, ref, poses, obs_state, law_p, told, stage_cmd, rotor_w, thrust,
        wrench, extra, W, raw, minv, qs, vf, af, qf, rf, com, vcom, acom, ring, arm_tau, log,
        log_extra,
    ) = borrowed(data)  # fmt: skip
    rho, additive, torque, arm, servo, sensor, wind, known_rho = borrowed(chunk)
    kind = ic[KIND]
    told_row = U  # what the observer is told: the commanded input, or the cascade's model
    if ic[LAW_CODE] != GIVEN_COMMAND and cascade_c[VEHICLE, MODEL_ON] != 0.0:
        told_row = TOLD
    for k in range(k_first, k_stop):
        i = k - k_first
        row = k // every - first_row if every > 0 and k % every == 0 else -1
        sample_observe(
            k, i, row, ic, pc, Q, V, sig, com, vcom, ref, poses, obs_c, obs_state, ring, sensor,
            log_extra, told_row,
        )  # fmt: skip
        if k > 0 and (k - 1) % check_every == 0:
            yield CHECK
        if ic[HAS_FF] != 0:
            yield FEEDFORWARD
        sample_command(
            k, i, row, ic, pc, Q, sig, command, ref, poses, law_p, cascade_c, allocation_t,
            inertia, rho, additive, torque, arm, ic[HAS_FF] != 0 and ic[FF_ON] != 0, stage_cmd,
            rotor_w, thrust, wrench, extra, log, log_extra, told_row == TOLD, told, known_rho,
        )  # fmt: skip
        if k == n and row < 0:
            return  # the last sample is only sampled, and this one is not logged
        for s in range(4):
            if kind == RIGID_EXACT:  # the pause numbers are the driver's protocol
                _arm_inputs(s, i, ic, pc, V, W, arm, vf, af, qf)
                yield RNEA + s
                _stage_wrench(s, ic, pc, wrench, rf, W, sig)
            yield s
            _stage_accel(
                s, i, ic, pc, Q, V, W, raw, minv, qs, servo, extra, wind, stage_cmd, thrust,
                arm_tau,
            )  # fmt: skip
            if s == 0:
                if row >= 0:
                    if kind == MULTIBODY:
                        yield LOG
                    sample_log(i, row, ic, pc, input_rows, torque, poses, V, W, rf, sig,
                               command, acom, arm_tau, log, log_extra)  # fmt: skip
                if k == n:
                    return
        yield MOVE
