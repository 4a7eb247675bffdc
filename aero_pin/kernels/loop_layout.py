"""The records the compiled rotorcraft loop works on, and how a plant's model is packed in.

The generator (:mod:`aero_pin.kernels.rotorcraft_generator`) reads and writes three records,
each a named tuple of arrays: :class:`LoopConstants` (what stays fixed over a run),
:class:`LoopData` (the state, the signals, the work buffers and the logs) and
:class:`LoopChunk` (the time-only tables of a chunk of samples). This module declares their
layouts once: the rows of ``sig``, the integer constants of ``ic`` (:data:`OBS_CODE` ..
:data:`ARM_Q`), the float fields of ``pc`` (:data:`FLOAT_LAYOUT` and the offsets read from
it), and packs a plant's :class:`~aero_pin.plants.loop_model.RotorcraftModel` into ``ic``
and ``pc`` (:func:`pack_model`).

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

from aero_pin.kernels import lie_group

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
