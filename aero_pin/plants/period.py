"""The rotorcraft control period, run by the compiled generator: :class:`PeriodRunner`.

The period is written once, in :mod:`aero_pin.kernels.rotorcraft_generator`: a generator that
does a sample's work and pauses wherever the plant needs Pinocchio. A runner holds what one
run of it needs (the plant's packed :class:`~aero_pin.plants.loop_model.RotorcraftModel`, the
data record with its batch axis, the law's and the observer's blocks) and the plant's own
Pinocchio calls for the pauses (each plant builds them beside the physics it implements:
:meth:`aero_pin.plants.rotorcraft.RotorcraftPlant.pause_calls`). Two callers drive it:

* the closed loop (:mod:`aero_pin.sim.rotorcraft_driver`), a chunk of samples at a time, the
  law and the observer compiled inside the generator;
* a plant's public ``step`` / ``true_gamma`` / ``log_extra`` (:meth:`PeriodRunner.period`),
  one period at a time with a given command (:data:`GIVEN_COMMAND`), which is how the Python
  loop of :mod:`aero_pin.sim.loop` runs a rotorcraft plant under a user's law or observer.

Pinocchio's results come back where the generator reads them (:func:`result_rows`): for a
single member, the buffers of the plant's ``Data`` objects themselves, read in place where a
view of the buffer shows what a call wrote (:func:`sees_writes`); otherwise rows of their
own, copied into by the calls.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from aero_pin.exceptions import ConfigError, DimensionError
from aero_pin.kernels import lie_group
from aero_pin.kernels import loop_layout as layout
from aero_pin.kernels import rotorcraft_generator as kernels
from aero_pin.kernels.observers import NONE as NO_OBSERVER
from aero_pin.kernels.pose import POSE_SIZE
from aero_pin.plants import signals

GIVEN_COMMAND = kernels.GIVEN_COMMAND
"""The law code of a period whose commanded thrusts are given (written into the data
record's ``command`` before the run) instead of computed by a compiled cascade."""


class LawBlock(NamedTuple):
    """What the generator needs of the control law.

    Attributes:
        code: the channel law's kernel code, or :data:`GIVEN_COMMAND`.
        params: its packed state (N, rows, 6).
        cascade_constants: the cascade's constant block (:mod:`aero_pin.kernels.cascade`).
        reference: the attitude-reference filter's initial value, rate and acceleration
            (3, N, 2) [rad, rad/s, rad/s^2].
        has_feedforward: the law has a feed-forward to call at every sample.
        told: the cascade's told-input record (:func:`aero_pin.kernels.told_input.told_into`),
            (1, N, 6) of zeros when it has no vehicle model.
        known: the rotors' effectiveness the cascade's allocation knows
            (:class:`~aero_pin.control.fault_detection.KnownEffectiveness`), tabulated per
            chunk; None: healthy (the least-norm allocation does not read it).
    """

    code: int
    params: np.ndarray
    cascade_constants: np.ndarray
    reference: np.ndarray
    has_feedforward: bool
    told: np.ndarray
    known: Any = None

    @classmethod
    def given(cls, n_batch: int) -> LawBlock:
        """The block of a period whose command is given (no law runs)."""
        return cls(
            GIVEN_COMMAND, np.zeros((n_batch, 1, 6)), np.zeros((1, 1)),
            np.zeros((3, n_batch, 2)), False, np.zeros((1, n_batch, 6)),
        )  # fmt: skip


class ObserverBlock(NamedTuple):
    """What the generator needs of the observer: its kernel code, constants and packed state
    (N, rows, 6) (:mod:`aero_pin.kernels.observers`)."""

    code: int
    constants: np.ndarray
    state: np.ndarray

    @classmethod
    def none(cls, n_batch: int) -> ObserverBlock:
        """No observer (gamma_hat stays zero)."""
        return cls(NO_OBSERVER, np.zeros(1), np.zeros((n_batch, 1, 6)))


class PeriodOutcome(NamedTuple):
    """One control period of a rotorcraft plant under given commanded thrusts.

    Attributes:
        next_state: ``(Q, V)`` (or ``(Q, V, W)``, as the state given) at the end of the
            period (None when it was not integrated: the run's last sample is only sampled).
        true_gamma: the true lumped uncertainty at the sample (N, 6) (the plant's
            ``true_gamma``), or None when the period was not logged.
        signals: the plant's logged signals at the sample (:mod:`aero_pin.plants.signals`,
            all but the cascade's), or None when the period was not logged.
        first_stage_accel: the generalised acceleration at the period's first RK stage
            (N, nv) [m/s^2, rad/s^2].
        thrust: the applied rotor thrusts at the sample (N, n) [N].
    """

    next_state: tuple[np.ndarray, ...] | None
    true_gamma: np.ndarray | None
    signals: dict[str, np.ndarray] | None
    first_stage_accel: np.ndarray
    thrust: np.ndarray


LAW_SIGNALS = ("attitude_reference_rad",)
"""The logged signals the cascade writes, not the plant."""


class Chunks:
    """The plant's time-only stage tables a chunk at a time (or one period at a time), with
    stand-ins for the tables it does not have (healthy rotors, no additive terms, no torque,
    no servo, a noiseless sensor)."""

    def __init__(self, plant, n_batch: int, known: Any = None) -> None:
        self.known = known
        """The law's known effectiveness (``known_rho``, :class:`LawBlock`), or None."""
        self.tables: dict[str, Any] = {"sensor": None, "wind": None, **plant.stage_tables()}
        self.size = self.tables["arm"].chunk_steps
        if any(t is not None and t.chunk_steps != self.size for t in self.tables.values()):
            raise ValueError("the plant's stage tables have different chunk sizes")
        self.n_batch = n_batch
        n = plant.n_rotors
        self._stand_ins = {
            "rho": np.ones((self.size, 3, n)),
            "torque": np.zeros((self.size, 3)),
            "servo": np.zeros((self.size, 3, 0)),
            "sensor": np.zeros((self.size, 1, 12)),
            "wind": np.zeros((self.size, 3, 1, 3)),
        }
        self._stand_ins_known = np.ones((self.size, n))
        self._no_additive = np.zeros((self.size, 0, 1, 6))

    def at(self, k_first: int) -> layout.LoopChunk:
        """The chunks starting at step ``k_first``; a stand-in has the full chunk length."""
        return self._chunk(lambda table: table.chunk(k_first), self.size, k_first)

    def one(self, k: int) -> layout.LoopChunk:
        """The one-step chunk of step ``k`` (the rows :meth:`StageTable.stages` gives)."""
        return self._chunk(lambda table: table.stages(k)[None], 1, k)

    def _known(self, k_first: int, count: int) -> np.ndarray:
        """``known_rho`` of steps ``k_first ..`` (count, n)."""
        if self.known is None:
            return self._stand_ins_known[:count]
        return self.known.block(k_first, count)

    def _chunk(self, read, size: int, k_first: int) -> layout.LoopChunk:
        tables = self.tables
        out = {"arm": read(tables["arm"])}
        for name, stand_in in self._stand_ins.items():
            table = tables[name]
            out[name] = stand_in[:size] if table is None else read(table)
        for name, axis in (("sensor", 1), ("wind", 2)):  # one row for all, or one per member
            if out[name].shape[axis] not in (1, self.n_batch):
                raise DimensionError(
                    f"the {name} table has {out[name].shape[axis]} members but the state has "
                    f"{self.n_batch}; give one seed per member"
                )
        if tables["additive"] is None:
            out["additive"] = self._no_additive[:size]
        else:
            additive = read(tables["additive"])
            additive = additive.reshape(additive.shape[:2] + (-1, 6))
            if additive.shape[2] not in (1, self.n_batch):
                raise DimensionError(
                    f"the additive accelerations have {additive.shape[2]} rows but the state "
                    f"has {self.n_batch} members; give one noise seed per member"
                )
            out["additive"] = additive
        return layout.LoopChunk(**out, known_rho=self._known(k_first, len(out["arm"])))


class MemberStage(NamedTuple):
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


CONFIG_ORIGIN = (0, 0, 0, 1)
"""The configuration each CF4 stage's move starts from: Q2 and Q3 from q, Q4 from Q2
(:class:`aero_pin.dynamics.cf4.CommutatorFreeRK4`)."""


class Pauses:
    """The data record's arrays as the plant's pause calls see them, member by member.

    Attributes:
        data: the :class:`~aero_pin.kernels.loop_layout.LoopData`.
        rows: each Pinocchio result's per-member rows (:func:`result_rows`; None: read in
            place), by the name :meth:`RotorcraftPlant.result_buffers` gives.
        configs: each member's stage configurations.
    """

    def __init__(self, data: layout.LoopData, rows: dict[str, list]) -> None:
        self.data = data
        self.rows = rows
        n = data.Q.shape[0]
        self.members = range(n)
        self.configs = [[data.Q[b], None, None, None] for b in self.members]
        W = data.W
        self._moves = [[None] + [W[b, lie_group.INC + j] for j in range(3)] for b in self.members]

    def stage(self, s: int) -> list[MemberStage]:
        """Each member's inputs and outputs at CF4 stage ``s``."""
        data, j = self.data, kernels.STAGE_TIME[s]
        velocity = [data.W[b, lie_group.VEL + s] if s else data.V[b] for b in self.members]
        return [
            MemberStage(
                self.configs[b],
                self._moves[b][s],
                velocity[b],
                data.wrench[b, j],
                self.rows["ddq"][b],
                b,
            )  # fmt: skip
            for b in self.members
        ]


def sees_writes(read, call) -> bool:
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


def result_rows(read, n_batch: int, in_place: bool) -> tuple[np.ndarray, list]:
    """``(array, rows)``: where the generator reads a Pinocchio result (N, ...), and the rows
    the calls copy each member's result into (None: nothing to copy). In place
    (``in_place``, a single run), the array is a view of the buffer ``read()`` returns;
    otherwise (a batch, whose members' calls all write that one buffer, or a buffer that
    fails :func:`sees_writes`) it has rows of its own."""
    output = read()
    if in_place:
        return output[None], [None] * n_batch
    rows = np.zeros((n_batch, *output.shape))
    return rows, list(rows)


RESULTS = {
    "ddq": lambda n_batch: np.zeros((n_batch, 0)),
    "Minv": lambda n_batch: np.zeros((n_batch, 0, 0)),
    "tau": lambda n_batch: np.zeros((n_batch, 0)),
    "com": lambda n_batch: np.zeros((0, 3)),
    "vcom": lambda n_batch: np.zeros((0, 3)),
    "acom": lambda n_batch: np.zeros((0, 3)),
}
"""The Pinocchio results the generator reads, with the stand-in of a plant that has none
(no columns; the point: no rows, so the true gamma uses the airframe point)."""


class PeriodRunner:
    """One plant's period for a batch of ``n_batch`` members: the data record and the
    plant's pause calls, ready to run the generator over any samples.

    Args:
        plant: a rotorcraft plant. n_batch: members. law, observer: their blocks.
        log: the log buffer (rows, N, 36) the generator writes the channels into (the
            plant's and the cascade's signals go to ``data.log_extra``, allocated here with
            as many rows).
    """

    def __init__(
        self, plant, n_batch: int, law: LawBlock, observer: ObserverBlock, log: np.ndarray
    ) -> None:
        self.plant = plant
        model = plant.loop_model()
        if law.code == GIVEN_COMMAND and model.sensing:
            raise ConfigError(
                f"the {plant.name} plant's [sensing] runs in the compiled closed loop only (the "
                "shipped cascade with a compiled observer); a controller or observer of your "
                "own, or a plant stepped from Python, would see the true state: drop [sensing]"
            )
        self.model = model
        nv = plant.model.nv
        self.columns = signals.columns(model.n_arm, model.n_rotors)
        ints, floats = layout.pack_model(
            model, self.columns, observer.code, law.code, law.has_feedforward
        )
        self.ints = ints
        self.constants = layout.LoopConstants(
            ints, floats, observer.constants, law.cascade_constants, model.allocation_t,
            model.inertia_kg_m2, model.input_allocation,
        )  # fmt: skip
        results = {name: make(n_batch) for name, make in RESULTS.items()}
        row_lists: dict[str, list] = {name: [None] * n_batch for name in results}
        for name, (read, call) in plant.result_buffers(n_batch).items():
            in_place = n_batch == 1 and sees_writes(read, call)
            results[name], row_lists[name] = result_rows(read, n_batch, in_place)
        exact = model.kind == kernels.RIGID_EXACT
        full = plant.robot.model
        n_full = full.nv if exact else 0
        Q = np.zeros((n_batch, plant.model.nq))
        self.data = layout.LoopData(
            Q, np.zeros((n_batch, nv)), np.zeros((layout.SIGNALS, n_batch, 6)),
            np.zeros((n_batch, model.n_rotors)), np.array(law.reference, dtype=float),
            np.empty((n_batch, POSE_SIZE)), observer.state, law.params,
            np.array(law.told, dtype=float), np.empty((n_batch, 3, model.n_rotors)),
            np.zeros((n_batch, model.n_rotors)), np.empty((n_batch, 3, model.n_rotors)),
            np.empty((n_batch, 3, nv)),
            np.zeros((n_batch, 3, 6)), np.zeros((n_batch, layout.WORK_ROWS, nv)),
            results["ddq"], results["Minv"], Q.copy(), np.zeros((n_batch, n_full)),
            np.zeros((n_batch, n_full)),
            np.tile(pin.neutral(full), (n_batch, 1)) if exact else np.zeros((n_batch, 0)),
            results["tau"], results["com"], results["vcom"], results["acom"],
            np.zeros((model.sense_delay_steps + 1, n_batch, 12)),
            np.zeros((n_batch, model.n_arm)), log,
            np.empty((log.shape[0], n_batch, signals.extra_floats(model.n_arm, model.n_rotors))),
        )  # fmt: skip
        self.pauses = Pauses(self.data, row_lists)
        self.calls = plant.pause_calls(self.pauses)
        self.chunks = Chunks(plant, n_batch, law.known)
        pin_model, integrate = plant.model, pin.integrate
        W = self.data.W
        moves = [(Q[b], W[b, lie_group.MOVE], W[b, lie_group.MOVE + 1]) for b in range(n_batch)]
        after_move = self.calls.get(kernels.MOVE)
        self.tracks_point = law.code != GIVEN_COMMAND
        """The channels are read (a closed-loop run), so the plant's calls after each move
        run; a period under a given command reads no channel and skips them."""

        def move() -> None:
            for q, first, then in moves:
                q[...] = integrate(pin_model, integrate(pin_model, q, first), then)
            if after_move is not None:
                after_move()

        def bare_move() -> None:
            for q, first, then in moves:
                q[...] = integrate(pin_model, integrate(pin_model, q, first), then)

        self.move = move if self.tracks_point else bare_move
        self.after_move = after_move if self.tracks_point else None
        self.k = 0

    def start(self, state: tuple[np.ndarray, ...], k: int) -> None:
        """Set the state ``(Q, V)`` (N, nq), (N, nv), or ``(Q, V, W)`` with the rotor speeds
        W (N, n) [rad/s], and the sample ``k`` the next run starts at."""
        self.data.Q[...] = state[0]
        self.data.V[...] = state[1]
        if len(state) > 2:
            self.data.rotor_w[...] = state[2]
        self.k = k
        if self.after_move is not None:
            self.after_move()

    def run(
        self,
        k_stop: int,
        n: int,
        every: int,
        first_row: int,
        check_every: int,
        chunk: layout.LoopChunk,
        loop_event: Callable[[int, int], bool],
    ) -> bool:
        """Run samples ``self.k .. k_stop - 1`` (the rows of ``chunk``); returns whether
        ``loop_event`` stopped the run. ``self.k`` counts the periods integrated.

        Args:
            k_stop: the first sample not run. n: the run's last sample (only sampled).
            every: the log's decimation (0: log nothing). first_row: the log row of sample 0
                minus the buffer's first row (the buffer holds rows from there on).
            check_every: samples between two envelope checks.
            chunk: the time-only tables from sample ``self.k`` on.
            loop_event: ``loop_event(event, k)`` for the loop's own pauses
                (:data:`~aero_pin.kernels.rotorcraft_generator.CHECK`, ``FEEDFORWARD``);
                True stops the run.
        """
        calls, move, k = self.calls, self.move, self.k
        LOG, MOVE, RNEA = kernels.LOG, kernels.MOVE, kernels.RNEA
        log_call = calls.get(LOG)
        stopped = False
        for event in kernels.run_chunk(
            k, k_stop, n, every, first_row, check_every, self.constants, self.data, chunk
        ):
            if event < LOG or event >= RNEA:  # a stage's Pinocchio calls
                calls[event]()
            elif event == MOVE:
                move()
                k += 1
            elif event == LOG:
                log_call()
            elif loop_event(event, k):
                stopped = True
                break
        self.k = k
        return stopped

    def period(
        self, state, k: int, command: np.ndarray, integrate: bool, log: bool
    ) -> PeriodOutcome:
        """One period from ``state`` at sample ``k`` under the commanded thrusts ``command``
        (N, n) [N]: logged when ``log``, integrated when ``integrate`` (else only sampled)."""
        if self.tracks_point:
            raise ValueError("a period under a given command needs LawBlock.given()")
        data = self.data
        self.start(state, k)
        data.command[...] = command
        n = k + 1 if integrate else k
        self.run(k + 1, n, 1 if log else 0, k, 1 << 62, self.chunks.one(k), _no_loop_event)
        true_gamma = plant_signals = None
        if log:
            extra, columns = data.log_extra[0], self.columns
            plant_signals = {
                name: extra[:, where].copy()
                for name, where in columns.items()
                if name not in LAW_SIGNALS
            }
            true_gamma = data.log[0, :, 30:36].copy()
            # no sensor runs under a given command: what the parts saw is the truth (the
            # plant's channels, cached per state; the generator's channel point is not kept)
            plant_signals["measured_channels"] = np.concatenate(self.plant.channels(state), axis=1)
        next_state: tuple[np.ndarray, ...] | None = None
        if self.k > k:
            next_state = (data.Q.copy(), data.V.copy())
            if len(state) > 2:
                next_state += (data.rotor_w.copy(),)
        return PeriodOutcome(
            next_state,
            true_gamma,
            plant_signals,
            data.W[:, lie_group.ACC].copy(),
            data.thrust[:, 0].copy(),
        )


def _no_loop_event(event: int, k: int) -> bool:
    return False


Buffers = dict[str, tuple[Callable[[], Any], Callable[[], Any]]]
"""A plant's Pinocchio result buffers: name -> ``(read, call)``, ``read()`` the buffer and
``call()`` one call that writes it (for :func:`sees_writes`)."""
