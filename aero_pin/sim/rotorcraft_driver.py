"""The compiled rotorcraft closed loop: a rotorcraft plant, a built-in cascade and observer.

:func:`aero_pin.sim.loop.run_closed_loop` hands a run here when :func:`rotorcraft_parts`
finds compiled forms for every part: a built-in rotorcraft plant (``rigid-lumped``,
``rigid-pitch-exact``, ``rigid-exact``, ``multibody``; exactly these classes, since a
subclass may override a method), a :class:`~aero_pin.control.cascade.CascadeLaw` around the
NFTSMC or the SMC with no feed-forward or a built-in one, and a built-in observer.

The loop iterates one compiled generator per chunk of the plant's stage tables
(:func:`aero_pin.kernels.rotorcraft_generator.run_chunk`, 500 samples; the chunks are those
:meth:`aero_pin.plants.time_table.StageTable.stages` reads, so the time-only inputs are the
same numbers). The generator pauses wherever the plant needs Pinocchio, and this module
makes the calls: the CF4 stage configurations (``integrate``), each stage's dynamics
(:func:`_stage_calls`), the configuration's final move, the multibody channel point and the
logged sample's centre-of-mass acceleration (the plant's own ``point_at``) and arm
reaction's RNEA (:func:`_multibody_point_calls`), the law's feed-forward, and the envelope
check. A single run reads the calls' results where Pinocchio wrote them, in the plant's
``Data`` objects (:func:`_outputs`); nothing else calls Pinocchio on those objects during a
run (the exact feed-forward has a reaction model of its own), so each result is still there
when the generator reads it, right after the pause.

:func:`_stage_calls` makes the Pinocchio calls of each plant's ``_stage_accel`` (the rigid
bodies' WORLD-convention ABA; the multibody ABA and Minv, whose servo correction is then
compiled; the rigid-exact RNEA and ABA), and the CF4 sequence is that of
:class:`aero_pin.dynamics.cf4.CommutatorFreeRK4`: the Python loop runs those, and the tests
keep the two in step (the same bits on every shipped scenario, four plants, batches, decimated
logs, diverging runs and other robots).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from aero_pin import interrupts
from aero_pin.control.cascade import CascadeLaw
from aero_pin.control.feedforward import ExactFeedForward, FeedForward, LumpedFeedForward
from aero_pin.control.law import has_kernel_law
from aero_pin.exceptions import DimensionError
from aero_pin.kernels import lie_group
from aero_pin.kernels import rotorcraft_generator as kernels
from aero_pin.kernels.pose import POSE_SIZE
from aero_pin.plants import signals
from aero_pin.plants.multibody import MultibodyPlant
from aero_pin.plants.rigid import RigidExactPlant, RigidLumpedPlant, RigidPitchExactPlant
from aero_pin.sim.compiled import observer_parts
from aero_pin.sim.timing_check import check_timings
from aero_pin.timing import Timing

ROTORCRAFT_PLANTS = (RigidLumpedPlant, RigidPitchExactPlant, RigidExactPlant, MultibodyPlant)
"""The plant classes this loop runs (exactly these)."""
FEEDFORWARDS = (FeedForward, LumpedFeedForward, ExactFeedForward)
"""The feed-forwards it runs (exactly these; called from the loop at every sample)."""


@dataclass(frozen=True)
class RotorcraftParts:
    """What the kernels need from the law and the observer (as
    :class:`aero_pin.sim.compiled.CompiledParts`), plus the cascade's constants, the
    filter's initial state (3, N, 2) and the law's feed-forward (called between pauses)."""

    law_code: int
    law_params: np.ndarray
    cascade_constants: np.ndarray
    reference: np.ndarray
    obs_code: int
    obs_constants: np.ndarray
    obs_state: np.ndarray
    feedforward: FeedForward


def rotorcraft_parts(plant, law, observer, law_state, obs_state, timing: Timing):
    """The kernels' inputs if plant, law and observer all have compiled forms, else None.

    Raises:
        ConfigError: a part was built for another timing than ``timing``, the run's
            (:func:`~aero_pin.sim.timing_check.check_timings`).
    """
    check_timings(timing, plant, law, observer)
    if type(plant) not in ROTORCRAFT_PLANTS or type(law) is not CascadeLaw:
        return None
    if not has_kernel_law(law.controller) or type(law.feedforward) not in FEEDFORWARDS:
        return None
    obs = observer_parts(observer, obs_state, timing, law_state.ref.shape[0])
    if obs is None:
        return None
    obs_code, obs_constants, obs_packed = obs
    reference = np.stack((law_state.ref, law_state.ref_rate, law_state.ref_accel))
    return RotorcraftParts(
        law.controller.law_code,
        law_state.controller.packed,
        law._constants,
        np.ascontiguousarray(reference, dtype=float),
        obs_code,
        obs_constants,
        obs_packed,
        law.feedforward,
    )


class _Chunks:
    """The plant's time-only stage tables a chunk at a time, with stand-ins for the tables
    it does not have (healthy rotors, no additive terms, no torque, no servo)."""

    def __init__(self, plant, n_batch: int) -> None:
        self.tables = plant.stage_tables()
        self.size = self.tables["arm"].chunk_steps
        if any(t is not None and t.chunk_steps != self.size for t in self.tables.values()):
            raise ValueError("the plant's stage tables have different chunk sizes")
        self.n_batch = n_batch
        self._healthy = np.ones((self.size, 3, plant.n_rotors))
        self._no_additive = np.zeros((self.size, 0, 1, 6))
        self._no_torque = np.zeros((self.size, 3))
        self._no_servo = np.zeros((self.size, 3, 0))

    def at(self, k_first: int) -> kernels.LoopChunk:
        """The chunks starting at step ``k_first`` (a ``LoopChunk``); a stand-in has the
        full chunk length."""
        tables = self.tables
        out = {"arm": tables["arm"].chunk(k_first)}
        for name, stand_in in (
            ("rho", self._healthy),
            ("torque", self._no_torque),
            ("servo", self._no_servo),
        ):
            out[name] = stand_in if tables[name] is None else tables[name].chunk(k_first)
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
        return kernels.LoopChunk(**out)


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
    n, every = timing.n_steps, timing.log_every
    constants = plant.loop_model()
    has_ff = type(parts.feedforward) is not FeedForward
    n_arm, n_rotors = constants.n_arm, constants.n_rotors
    columns = signals.columns(n_arm, n_rotors)
    ints, floats = kernels.pack_model(constants, columns, parts.obs_code, parts.law_code, has_ff)
    kind = constants.kind
    extra_log = np.empty((log.buffer.shape[0], n_batch, signals.extra_floats(n_arm, n_rotors)))
    for name, where in columns.items():
        log.extra[name] = extra_log[:, :, where]
    sig = np.zeros((kernels.SIGNALS, n_batch, 6))
    sig[kernels.TARGET] = target
    command = np.zeros((n_batch, n_rotors))
    ref, poses = parts.reference.copy(), np.empty((n_batch, POSE_SIZE))
    thrust = np.empty((n_batch, 3, n_rotors))
    wrench, extra = np.empty((n_batch, 3, nv)), np.zeros((n_batch, 3, 6))
    W = np.zeros((n_batch, kernels.WORK_ROWS, nv))
    qs = Q.copy()
    multibody = kind == kernels.MULTIBODY
    full = plant.robot.model
    exact = kind == kernels.RIGID_EXACT
    qf = np.tile(pin.neutral(full), (n_batch, 1)) if exact else np.zeros((n_batch, 0))
    vf, af = (np.zeros((n_batch, full.nv if exact else 0)) for _ in range(2))
    out = _outputs(plant, kind, n_batch)
    (raw, raw_rows), (minv, minv_rows), (rf, rf_rows) = out["ddq"], out["Minv"], out["tau"]
    points = [out[name] for name in ("com", "vcom", "acom")]
    com, vcom, acom = (p[0] for p in points)
    feedforward = parts.feedforward
    stage_calls = _stage_calls(
        plant, kind, Q, V, W, raw_rows, minv_rows, qs, qf, vf, af, rf_rows, wrench
    )
    model, integrate = plant.model, pin.integrate
    members = range(n_batch)
    moves = [(Q[b], W[b, lie_group.MOVE], W[b, lie_group.MOVE + 1]) for b in members]
    chunks = _Chunks(plant, n_batch)
    LOG, MOVE, CHECK, RNEA = kernels.LOG, kernels.MOVE, kernels.CHECK, kernels.RNEA
    status, k0, k = "", 0, 0
    if multibody:
        move_point, log_point = _multibody_point_calls(plant, Q, V, W, points, rf_rows)
        move_point()
    fixed = kernels.LoopConstants(
        ints,
        floats,
        parts.obs_constants,
        parts.cascade_constants,
        constants.allocation_t,
        constants.inertia_kg_m2,
        constants.input_allocation,
    )
    data = kernels.LoopData(
        Q, V, sig, command, ref, poses, parts.obs_state, parts.law_params, thrust, wrench,
        extra, W, raw, minv, qs, vf, af, qf, rf, com, vcom, acom, log.buffer, extra_log,
    )  # fmt: skip
    while k0 <= n and not status:
        chunk = chunks.at(k0)
        k_stop = min(n + 1, k0 + chunk.arm.shape[0])
        for event in kernels.run_chunk(k0, k_stop, n, every, check_every, fixed, data, chunk):
            if event < LOG or event >= RNEA:  # a stage's Pinocchio calls
                stage_calls[event]()
            elif event == MOVE:
                for q, move, then in moves:
                    q[...] = integrate(model, integrate(model, q, move), then)
                if multibody:
                    move_point()
                k += 1
            elif event == LOG:  # multibody only
                log_point()
            elif event == kernels.FEEDFORWARD:  # the law's own call, at its sample k
                w = feedforward(k, sig[kernels.X1], sig[kernels.X2])
                ints[kernels.FF_ON] = w is not None
                if w is not None:
                    sig[kernels.W_FF] = w
            elif event == CHECK:
                interrupts.raise_if_received()
                status = check(sig[kernels.X1], sig[kernels.X2], k * timing.dt_s)
                if status:
                    break
        k0 = k_stop
    count = (k - 1) // every + 1 if status else n // every + 1
    return status or "ok", count


def _outputs(plant, kind: int, n_batch: int) -> dict[str, tuple[np.ndarray, list]]:
    """The Pinocchio results the generator reads, each as ``(array, rows)``
    (:func:`_result_rows`): the ABA's ``ddq``; on the multibody plant ``Minv`` and the
    channel point's ``com``, ``vcom``, ``acom`` (its CoM data's element 0); on rigid-exact
    and multibody the arm reaction's RNEA ``tau``. A plant without one gets an array with
    no columns (the point: no rows, so the true gamma uses the airframe point).

    A single run reads each result in place where :func:`_sees_writes` finds that a view of
    the buffer shows what a call wrote (one test call per buffer, here)."""
    model, data = plant.model, plant.data
    q = pin.neutral(model)
    v, a = np.linspace(0.1, 0.6, model.nv), np.linspace(1.0, 2.0, model.nv)

    def aba():
        return pin.aba(model, data, q, v, a, pin.Convention.WORLD)

    def minverse():  # reuses the ABA (WORLD: docs/design.md 5.9)
        aba()
        return pin.computeMinverse(model, data)

    def point():  # writes com[0], vcom[0], acom[0]; None: the checks read them afresh
        plant.point_at(q, v, a)

    checks: dict[str, tuple[Callable[[], Any], Callable[[], Any]]] = {
        "ddq": (lambda: data.ddq, aba)
    }
    empty = {
        "Minv": np.zeros((n_batch, 0, 0)),
        "tau": np.zeros((n_batch, 0)),
        **{name: np.zeros((0, 3)) for name in ("com", "vcom", "acom")},
    }
    if kind == kernels.MULTIBODY:
        checks["Minv"] = (lambda: data.Minv, minverse)
        com_data = plant.point_at(q, v)
        for name in ("com", "vcom", "acom"):

            def read_point(name: str = name) -> Any:
                return getattr(com_data, name)[0]

            checks[name] = (read_point, point)
    if kind in (kernels.MULTIBODY, kernels.RIGID_EXACT):
        reaction = plant.reaction
        rq, rv = pin.neutral(reaction.model), np.linspace(0.1, 0.6, reaction.model.nv)

        def rnea():
            return pin.rnea(reaction.model, reaction.data, rq, rv, rv)

        checks["tau"] = (lambda: reaction.data.tau, rnea)
    out = {name: (array, [None] * n_batch) for name, array in empty.items()}
    for name, (read, call) in checks.items():
        out[name] = _result_rows(read, n_batch, n_batch == 1 and _sees_writes(read, call))
    return out


def _sees_writes(read, call) -> bool:
    """Whether a view of a Pinocchio buffer, ``read()`` before ``call()``, shows after it
    what the call wrote: what it returns (a copy of the buffer), or where it returns None a
    fresh ``read()``; and whether two reads see one address. (The binding this was written
    against passes for every buffer the loop reads; ``Minv`` passes because it also
    completes the upper triangle Pinocchio's algorithm fills, in place.)"""
    held = read()
    returned = call()
    fresh = read()
    written = fresh if returned is None else returned
    return (
        held.ctypes.data == fresh.ctypes.data
        and bool(np.any(written != 0.0))
        and np.array_equal(held, written)
    )


def _result_rows(read, n_batch: int, in_place: bool) -> tuple[np.ndarray, list]:
    """``(array, rows)``: where the generator reads a Pinocchio result (N, ...), and the rows
    the driver copies each member's result into (None: nothing to copy). In place
    (``in_place``, a single run), the array is a view of the buffer ``read()`` returns;
    otherwise (a batch, whose members' calls all write that one buffer, or a buffer that
    fails :func:`_sees_writes`) it has rows of its own."""
    output = read()
    if in_place:
        return output[None], [None] * n_batch
    rows = np.zeros((n_batch, *output.shape))
    return rows, list(rows)


class _MemberStage(NamedTuple):
    """One member's Pinocchio inputs and outputs at a CF4 stage."""

    configs: list
    """its stage configurations (``configs[0]`` is the live ``Q[b]``), written as made"""
    move: np.ndarray | None
    """the move that makes this stage's configuration (None at stage 0)"""
    velocity: np.ndarray
    wrench: np.ndarray
    """the rotor wrench at the stage's time"""
    ddq: np.ndarray | None
    """the row the ABA's result is copied into (None: read in place)"""
    member: int


def _stage_calls(plant, kind, Q, V, W, raw_rows, minv_rows, qs, qf, vf, af, rf_rows, wrench):
    """``calls[event]()``: the Pinocchio calls of a stage's pause for every member.

    Event s (0 .. 3), stage s: the stage configuration (``integrate``: Q2 and Q3 from q, Q4
    from Q2, as :class:`aero_pin.dynamics.cf4.CommutatorFreeRK4`), then ABA into
    ``raw_rows`` (the rows of :func:`_result_rows`; multibody: and Minv into ``minv_rows``,
    the configuration into ``qs``). For rigid-exact, event ``RNEA + s`` makes the configuration
    and runs the arm reaction's RNEA (into ``rf_rows``), then event s the ABA on the stage
    wrench ``W[b, TOTAL]``. Each pause has its own closure over its members' row views, so a
    pause costs one call and no lookups."""
    model, data = plant.model, plant.data
    aba, integrate, world = pin.aba, pin.integrate, pin.Convention.WORLD
    members = range(W.shape[0])
    origin = (0, 0, 0, 1)  # Q4 moves from Q2, Q2 and Q3 from q
    configs = [[Q[b], None, None, None] for b in members]  # configs[b][0] is the live Q[b]
    moves = [[None] + [W[b, lie_group.INC + j] for j in range(3)] for b in members]
    # the closures unpack tuples of row views, written with [...] = (a third of the time of
    # raw[b] = ..., measured)

    def rows(s) -> list[_MemberStage]:
        j = kernels.STAGE_TIME[s]
        velocity = [W[b, lie_group.VEL + s] if s else V[b] for b in members]
        return [
            _MemberStage(configs[b], moves[b][s], velocity[b], wrench[b, j], raw_rows[b], b)
            for b in members
        ]

    def rigid(s):
        o, at = origin[s], rows(s)  # unpacked as the _MemberStage fields

        def call():
            for c, move, v, w, out, _ in at:
                if move is not None:
                    c[s] = integrate(model, c[o], move)
                a = aba(model, data, c[s], v, w, world)
                if out is not None:
                    out[...] = a

        return call

    def multibody(s):
        o, minverse = origin[s], pin.computeMinverse
        at = [(*m[:5], minv_rows[m.member], qs[m.member]) for m in rows(s)]  # m[:5]: all but member

        def call():
            for c, move, v, w, out, minv_out, q_out in at:
                if move is not None:
                    c[s] = integrate(model, c[o], move)
                q = c[s]
                a = aba(model, data, q, v, w, world)
                if out is not None:
                    out[...] = a
                # Minv reuses that ABA (WORLD: docs/design.md 5.9)
                m = minverse(model, data)
                if minv_out is not None:
                    minv_out[...] = m
                q_out[...] = q

        return call

    def exact_rnea(s):
        o, rnea = origin[s], pin.rnea
        reaction_model, reaction_data = plant.reaction.model, plant.reaction.data
        at = [
            (m.configs, m.move, qf[b, 3:7], rf_rows[b], (qf[b], vf[b], af[b]))
            for b, m in enumerate(rows(s))
        ]

        def call():
            for c, move, attitude, out, inputs in at:
                if move is not None:
                    c[s] = integrate(model, c[o], move)
                attitude[...] = c[s][3:7]  # the airframe attitude of the stage
                tau = rnea(reaction_model, reaction_data, *inputs)
                if out is not None:
                    out[...] = tau

        return call

    def exact_aba(s):
        at = [(m.configs, m.velocity, W[m.member, kernels.TOTAL], m.ddq) for m in rows(s)]

        def call():
            for c, v, w, out in at:
                a = aba(model, data, c[s], v, w, world)
                if out is not None:
                    out[...] = a

        return call

    calls = [None] * (kernels.RNEA + 4)
    for s in range(4):
        if kind == kernels.RIGID:
            calls[s] = rigid(s)
        elif kind == kernels.MULTIBODY:
            calls[s] = multibody(s)
        else:
            calls[s], calls[kernels.RNEA + s] = exact_aba(s), exact_rnea(s)
    return calls


def _multibody_point_calls(plant, Q, V, W, points, rf_rows):
    """``(move_point, log_point)``: the multibody plant's Pinocchio calls for its channel
    point, the system CoM (the plant's own ``point_at``), after each move (its position and
    velocity) and for a logged sample after the first stage (its acceleration, and the RNEA
    of ``_arm_wrench``, whose reaction the generator computes). ``points`` are the
    :func:`_result_rows` of the CoM's position, velocity and acceleration, ``rf_rows`` the
    RNEA's."""
    point_at, reaction, rnea = plant.point_at, plant.reaction, pin.rnea
    members = range(Q.shape[0])
    (_, position), (_, velocity), (_, accel) = points
    a1, rows = W[:, lie_group.ACC], list(zip(Q, V, strict=True))

    def move_point():
        for b in members:
            data = point_at(*rows[b])
            if position[b] is not None:
                position[b][...] = data.com[0]
            if velocity[b] is not None:
                velocity[b][...] = data.vcom[0]

    def log_point():
        for b in members:
            q, v = rows[b]
            data = point_at(q, v, a1[b])
            if accel[b] is not None:
                accel[b][...] = data.acom[0]
            tau = rnea(reaction.model, reaction.data, q, v, a1[b])
            if rf_rows[b] is not None:
                rf_rows[b][...] = tau

    return move_point, log_point
