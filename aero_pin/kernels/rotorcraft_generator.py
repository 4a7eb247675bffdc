"""The rotorcraft control period, written once: a compiled generator that pauses for Pinocchio.

Every rotorcraft period the library runs is this generator (:func:`run_chunk`), driven by a
plant's :class:`aero_pin.plants.period.PeriodRunner`: the compiled closed loop
(:mod:`aero_pin.sim.rotorcraft_driver`, a chunk of samples per generator, the cascade and
the observer inside) and a plant's public ``step`` / ``true_gamma`` / ``log_extra`` (one
period under a given command, law code :data:`GIVEN_COMMAND`). The generator
does all the work of a sample but the Pinocchio calls and the feed-forward:
:func:`sample_observe` (the measured channels and the drift f, the observer from the second
sample on) and :func:`sample_command` (the cascade, the period's applied thrusts and stage
wrenches, the sample's log row up to the true uncertainty), the CF4 stage combinations and
the multibody servo (:func:`_stage_accel`), the rigid-exact reaction's RNEA inputs and stage
wrench (:func:`_arm_inputs`, :func:`_stage_wrench`), and the true lumped uncertainty and the
arm wrench; the log row's two parts are :mod:`aero_pin.kernels.loop_log`'s. It pauses,
yielding an event code, wherever the plant needs Pinocchio; the plant's own pause calls
(:meth:`aero_pin.plants.rotorcraft.RotorcraftPlant.pause_calls`) make them, write their
results into the arrays of the loop's records (:mod:`aero_pin.kernels.loop_layout`, which
names each array and packs the plant's model) and the runner resumes it.

The tests keep a Python version of the period as the oracle (``tests/oracles/
rotorcraft_period.py``: the same kernels of :mod:`aero_pin.kernels.rotorcraft`,
:mod:`aero_pin.kernels.cascade`, :mod:`aero_pin.kernels.observers` and the same Pinocchio
calls, in the same order, driven from Python), and the two log the same bits. One
difference of order: the envelope check of sample k comes after its channels and observer
(the Python loop checks first); a sample that fails the check is not logged, so the logs
are the same.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from aero_pin.kernels.air import (
    add_base_force,
    body_drag,
    body_to_world,
    ground_extra,
    rotor_drag,
    wind_in_body,
)
from aero_pin.kernels.borrowed import borrowed
from aero_pin.kernels.cascade import VEHICLE, cascade_into
from aero_pin.kernels.lie_group import ACC, V_NEXT, VEL, stage
from aero_pin.kernels.loop_layout import (
    AERO,
    ARM_Q,
    ARM_WRENCH,
    AXIS_AT,
    BODY_DRAG,
    C4,
    CF4_CONSTANTS,
    CLOSED_FORM,
    COL_AREF,
    COM,
    COM_IS_ORIGIN,
    COM_OFFSET,
    DRAG,
    FF_ON,
    FOLD,
    GAIN,
    GAMMA_HAT,
    GRAVITY,
    GROUND,
    GROUND_EFFECT,
    GYRO,
    HAS_EXTRA,
    HAS_FF,
    KD,
    KF_AT,
    KIND,
    KP,
    LAW_CODE,
    LIMITS,
    MASS,
    MEAS,
    MX1,
    MX2,
    N_ARM,
    N_ROTORS,
    OBS_CODE,
    POSITION_AT,
    RADIUS_AT,
    ROTOR_DRAG,
    ROTOR_DRAG_C,
    ROTOR_LAG,
    SENSE_DELAY,
    SENSE_EVERY,
    SENSING,
    SLEW,
    SPEED_MAX,
    TARGET,
    TAU_DOWN,
    TAU_MAX,
    TAU_UP,
    TO_BASE,
    TO_COM,
    TOLD,
    TOTAL,
    W_FF,
    X1,
    X2,
    F,
    S,
    U,
)
from aero_pin.kernels.loop_log import log_start, sample_log
from aero_pin.kernels.observers import observer_into
from aero_pin.kernels.paper_loop import drift_batch
from aero_pin.kernels.rotor_lag import rotor_stages_batch
from aero_pin.kernels.rotorcraft import (
    MULTIBODY,
    RIGID_EXACT,
    channels_batch,
    prepare_batch,
    reaction_from_rnea,
    servo_accel,
    twist_at_base,
)
from aero_pin.kernels.told_input import MODEL_ON, told_into

GIVEN_COMMAND = -1
"""The law code of a period whose commanded thrusts are given in ``command`` (no cascade
runs, and the cascade's attitude reference is not logged)."""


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
            record (:func:`aero_pin.kernels.told_input.told_into`, into ``sig[TOLD]``).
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
        log_start(i, row, ic, pc, Q, sig, poses, rho, arm, command, thrust, log, log_extra)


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
