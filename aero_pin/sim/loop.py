"""The sampled-data closed loop: plant, observer and controller at a fixed rate.

At each sample k (t_k = k dt): measure (x1, x2); the observer, given the virtual input held
over the last period, returns gamma_hat; the control law returns the plant input (held, ZOH,
while the plant integrates to t_{k+1}) and the virtual input u_k it amounts to. Everything
works on a leading batch axis, so N scenarios are one array computation and a single run is
N = 1.

Three checks guard a run. Before it starts, every part's declared timing must be the run's
(:func:`aero_pin.sim.timing_check.check_timings`), and :func:`check_run_memory` estimates the
memory its logs need and refuses a run above :data:`LOG_MEMORY_LIMIT_BYTES`. While it runs, every
:data:`CHECK_EVERY` steps the state must stay finite and inside the flight envelope: every
|channel| and |rate| below :data:`ENVELOPE_MAX_ABS`, the vehicle no more than
:data:`ENVELOPE_FALL_M` below its initial height, and tilted less than
:data:`ENVELOPE_TILT_DEG` from upright (cos(phi) cos(theta) > 0: the thrust axis still
points up). A run that leaves it stops as diverged (:class:`SimulationDiverged`, the samples
up to then in ``.partial``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from aero_pin import interrupts
from aero_pin.control.law import ControlLaw
from aero_pin.exceptions import ConfigError, RunTooLarge, SimulationDiverged
from aero_pin.kernels.observers import NONE as NO_OBSERVER
from aero_pin.kernels.observers import observer_batch
from aero_pin.params import CHANNELS as CHANNEL_NAMES
from aero_pin.plants import Plant
from aero_pin.plants.signals import extra_floats
from aero_pin.scenarios import Scenario
from aero_pin.sim.compiled import compiled_parts, run_compiled
from aero_pin.sim.result import SimResult
from aero_pin.sim.spec import RunSpec
from aero_pin.sim.timing_check import check_timings
from aero_pin.timing import Timing


@dataclass(frozen=True)
class LoopTiming:
    """How long, how often, and which samples to keep.

    Attributes:
        duration_s: run length [s].
        dt_s: control period [s] (``duration_s / dt_s`` whole).
        log_every: keep every n-th sample (1 keeps all).
        timing: the :class:`~aero_pin.timing.Timing` of (duration_s, dt_s), derived.
    """

    duration_s: float
    dt_s: float
    log_every: int = 1
    timing: Timing = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "timing", Timing(self.duration_s, self.dt_s))
        if not (
            isinstance(self.log_every, int)
            and not isinstance(self.log_every, bool)
            and self.log_every >= 1
        ):
            raise ConfigError(f"log_every = {self.log_every!r}; it must be an integer >= 1")

    @classmethod
    def of(cls, timing: Timing, log_every: int = 1) -> LoopTiming:
        """The loop timing of a run declared by ``timing``."""
        return cls(timing.duration_s, timing.dt_s, log_every)

    @property
    def n_steps(self) -> int:
        """Number of control periods."""
        return self.timing.n_steps


ENGINES = ("auto", "python", "compiled")
"""Valid ``engine`` values of :func:`run_closed_loop`."""

CHECK_EVERY = 100
"""Steps between two checks of the state (finite, inside the envelope); a diverged run stops
within this many steps."""

ENVELOPE_MAX_ABS = 1e6
"""Largest |channel position| [m | rad] or |rate| [m/s | rad/s] of a run that has not
diverged."""
ENVELOPE_FALL_M = 10.0
"""A vehicle more than this below its initial height [m] has fallen: the run diverged."""
ENVELOPE_TILT_DEG = 90.0
"""A vehicle tilted this far from upright [deg] (its thrust axis level or pointing down) has
lost attitude: the run diverged."""

LOGGED = ("x", "v", "u", "s", "gamma_hat", "gamma_true")
"""The signals logged at each kept sample, in buffer order."""

FLOATS_PER_SAMPLE = 6 * len(LOGGED)
"""Floats logged per kept sample and batch member (36), before a plant's own signals."""
LOG_MEMORY_LIMIT_BYTES = 4 * 2**30
"""The most memory a run's logs (and its noise table) may need: 4 GiB. A larger run is
refused before it starts (:func:`check_run_memory`)."""


def log_memory_bytes(
    n_steps: int, n_batch: int, log_every: int = 1, extra_floats: int = 0, noise_samples: int = 0
) -> int:
    """Bytes of the logs of a run: kept samples x batch members x (36 + ``extra_floats``)
    floats, plus its noise table (``noise_samples`` x members x 6)."""
    kept = n_steps // log_every + 1
    return 8 * n_batch * (kept * (FLOATS_PER_SAMPLE + extra_floats) + noise_samples * 6)


def _scenario_bytes(
    scenario: Scenario, plant: str, n_batch: int, log_every: int, n_rotors: int
) -> int:
    extra = 0
    if plant != "paper":  # the rotorcraft signals (aero_pin.plants.signals)
        extra = extra_floats(len(scenario.arm_motion.q0_rad), n_rotors)
    noise = 0
    if any(scenario.noise_bound):
        noise = math.floor(scenario.duration_s * scenario.noise_rate_hz) + 2
    return log_memory_bytes(scenario.n_steps, n_batch, log_every, extra, noise)


def _refuse_above_limit(scenario: Scenario, needed: int, n_batch: int, log_every: int) -> None:
    if needed <= LOG_MEMORY_LIMIT_BYTES:
        return
    kept = scenario.n_steps // log_every + 1
    every = f", every {log_every}th kept" if log_every > 1 else ""
    raise RunTooLarge(
        f"scenario {scenario.name!r}: duration_s = {scenario.duration_s:g} s at "
        f"control_rate_hz = {scenario.control_rate_hz:g} Hz is {scenario.n_steps} steps"
        f"{every} ({kept} samples x {n_batch} batch member{'s' if n_batch != 1 else ''}); "
        f"its logs would need about {needed / 2**30:.3g} GiB, above the limit of "
        f"{LOG_MEMORY_LIMIT_BYTES / 2**30:g} GiB; shorten duration_s, lower control_rate_hz "
        "or log every n-th sample (log_every)"
    )


def check_run_memory(spec: RunSpec) -> int:
    """The memory ``spec``'s logs need [bytes]; refused above :data:`LOG_MEMORY_LIMIT_BYTES`.

    Raises:
        RunTooLarge: naming duration_s, control_rate_hz and the estimate.
    """
    n_batch = len(spec.seeds)
    needed = _scenario_bytes(
        spec.scenario, spec.plant, n_batch, spec.log_every, spec.robot.n_rotors
    )
    _refuse_above_limit(spec.scenario, needed, n_batch, spec.log_every)
    return needed


def check_scenario_memory(
    scenario: Scenario,
    duration_s: float | None = None,
    plant: str = "multibody",
    n_batch: int = 1,
    log_every: int = 1,
    n_rotors: int = 6,
) -> int:
    """:func:`check_run_memory` for ``scenario`` (with ``duration_s`` if given, validated) on
    ``plant`` and a robot of ``n_rotors`` rotors before any spec is built; returns the
    estimate [bytes].

    Raises:
        ConfigError: ``duration_s`` is not a valid run length for the scenario.
        RunTooLarge: as :func:`check_run_memory`.
    """
    if duration_s is not None:
        scenario = dataclasses.replace(scenario, duration_s=duration_s)
    needed = _scenario_bytes(scenario, plant, n_batch, log_every, n_rotors)
    _refuse_above_limit(scenario, needed, n_batch, log_every)
    return needed


def _outside_envelope(x1: np.ndarray, x2: np.ndarray, z0: np.ndarray, t: float) -> str:
    """Why the state (N, 6) is outside the envelope at ``t``, or "" when it is inside."""
    if not (np.isfinite(x1).all() and np.isfinite(x2).all()):
        return f"diverged: non-finite state by t = {t:.6g} s"
    for values, what in ((x1, "position"), (x2, "rate")):
        big = np.abs(values)
        if big.max() > ENVELOPE_MAX_ABS:
            member, channel = (int(i) for i in np.unravel_index(int(np.argmax(big)), big.shape))
            return (
                f"diverged: channel {CHANNEL_NAMES[channel]} {what} = "
                f"{values[member, channel]:.3g} by t = {t:.6g} s (|value| above "
                f"{ENVELOPE_MAX_ABS:g})"
            )
    drop = z0 - x1[:, 2]
    if drop.max() > ENVELOPE_FALL_M:
        member = int(np.argmax(drop))
        return (
            f"diverged: the vehicle fell {drop[member]:.3g} m below its initial height by "
            f"t = {t:.6g} s (the envelope allows {ENVELOPE_FALL_M:g} m)"
        )
    upright = np.cos(x1[:, 3]) * np.cos(x1[:, 4])
    limit = math.cos(math.radians(ENVELOPE_TILT_DEG))
    if upright.min() <= limit + 1e-12:
        member = int(np.argmin(upright))
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(upright[member])))))
        return (
            f"diverged: the vehicle tilted {tilt:.0f} deg from upright by t = {t:.6g} s "
            f"(phi {x1[member, 3]:.3g}, theta {x1[member, 4]:.3g} rad; the envelope allows "
            f"less than {ENVELOPE_TILT_DEG:g} deg)"
        )
    return ""


class _Log:
    """One preallocated buffer (n, N, 6 * len(LOGGED)); a sample is one concatenate."""

    def __init__(self, n_samples: int, n_batch: int) -> None:
        self.buffer = np.empty((n_samples, n_batch, 6 * len(LOGGED)))
        self.extra: dict[str, np.ndarray] = {}
        self.count = 0

    def append(self, extra: dict[str, np.ndarray], *values: np.ndarray) -> None:
        j = self.count
        np.concatenate(values, axis=1, out=self.buffer[j])
        for name, value in extra.items():
            if name not in self.extra:  # np.empty: pages are committed as samples arrive
                self.extra[name] = np.empty((self.buffer.shape[0],) + value.shape)
                self.extra[name][:j] = np.nan  # a signal that starts late: none before
            self.extra[name][j] = value
        self.count = j + 1

    def last_finite(self) -> int:
        """Number of leading samples that are entirely finite."""
        finite = np.isfinite(self.buffer[: self.count]).all(axis=(1, 2))
        return self.count if finite.all() else int(np.argmin(finite))

    def arrays(self, count: int) -> dict[str, np.ndarray]:
        """The first ``count`` samples, one (count, N, 6) array per logged signal."""
        kept = self.buffer[:count]
        return {name: kept[:, :, 6 * i : 6 * i + 6].copy() for i, name in enumerate(LOGGED)}

    def extra_arrays(self, count: int) -> dict[str, np.ndarray]:
        """The first ``count`` samples of each plant-specific signal."""
        return {name: values[:count].copy() for name, values in self.extra.items()}


def _observer_stepper(observer, obs_state, timing: Timing, n_batch: int):
    """``step(x2, u_prev, f, g) -> gamma_hat``: an observer's kernel on its packed state (no
    packing per sample) when it has one, any other observer through its own ``step``."""
    form = observer.kernel_form(obs_state, timing, n_batch)
    if form is not None and form[0] != NO_OBSERVER:
        code, consts, block = form
        return lambda x2, u_prev, f, g: observer_batch(code, consts, block, x2, u_prev, f, g)
    holder = [obs_state]

    def step(x2, u_prev, f, g):
        holder[0], gamma_hat = observer.step(holder[0], x2, u_prev, f, g, timing)
        return gamma_hat

    return step


def _python_loop(
    plant, law, observer, state, obs_state, law_state, target, timing, log, z0, f
) -> str:
    """The loop in Python, one call of each part per sample, from ``state`` with its drift
    ``f`` and initial height ``z0``; returns the status."""
    dt, n = timing.dt_s, timing.n_steps
    step_observer = _observer_stepper(observer, obs_state, timing.timing, target.shape[0])
    g, drift = plant.nominal.input_gain, plant.nominal.drift
    x1, x2 = plant.channels(state)
    gamma_hat = np.zeros_like(x1)
    u_prev = gamma_hat
    status = "ok"
    # Overflow on the way to inf is expected in a diverging run; it is detected explicitly.
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(n + 1):
            if k > 0:
                gamma_hat = step_observer(x2, u_prev, f, g)
            logged = k % timing.log_every == 0
            law_extra = law.log_extra(law_state, target) if logged else None
            law_state, command, u, s = law(law_state, x1, x2, target, f, g, gamma_hat)
            if logged:
                gamma = plant.true_gamma(state, k, command)
                extra = plant.log_extra(state, k, command)
                if law_extra:
                    extra = extra | law_extra
                log.append(extra, x1, x2, u, s, gamma_hat, gamma)
            if k == n:
                break
            state = plant.step(state, k, command)
            x1, x2 = plant.channels(state)
            if k % CHECK_EVERY == 0:
                interrupts.raise_if_received()
                status = _outside_envelope(x1, x2, z0, (k + 1) * dt) or status
                if status != "ok":
                    break
            f = drift(x2)
            u_prev = law.observer_input(law_state, u)
    return status


def run_closed_loop(
    plant: Plant,
    law: ControlLaw,
    observer,
    x0: np.ndarray,
    v0: np.ndarray,
    target: np.ndarray,
    timing: LoopTiming,
    metadata: dict | None = None,
    spec: RunSpec | None = None,
    engine: str = "auto",
) -> SimResult:
    """Simulate the loop and return the logged result.

    Two engines give the same numbers bit for bit: a compiled loop, used when plant, law and
    observer all say they have compiled forms (the paper plant with a channel law whose
    controller has a kernel: :mod:`aero_pin.sim.compiled`; a rotorcraft plant with a cascade
    around such a controller and any feed-forward: :mod:`aero_pin.sim.rotorcraft_driver`;
    both with an observer that has a kernel), and this module's Python loop, which calls each
    part once per sample and runs any parts (a rotorcraft plant's ``step`` is still the
    compiled period, one period per call).

    Args:
        plant, law, observer: the three parts (law: ``aero_pin.control.law``, observer:
            ``aero_pin.observers``).
        x0, v0: initial channel positions and rates (N, 6).
        target: constant set-points x_d (N, 6); reference rate and acceleration are zero.
        timing: duration, control period, logging decimation.
        metadata: stored with the result.
        spec: the run spec, stored with the result (its timing must be ``timing``'s).
        engine: ``"auto"`` (compiled when possible), ``"python"`` or ``"compiled"`` (an
            error when the parts have no compiled form).

    Raises:
        ConfigError: the plant was built for another control period or a shorter run, or
            another part (law, feed-forward, controller, observer) for another period.
        RunTooLarge: the logs would need more than :data:`LOG_MEMORY_LIMIT_BYTES`.
        SimulationDiverged: the state became NaN or inf or left the envelope (see the module
            docstring); ``.partial`` is the result up to the last finite sample (up to the
            check that found it outside), with ``complete = False``.
    """
    check_timings(timing.timing, plant, law, observer)
    if spec is not None and not (
        spec.timing.same_step(timing.timing) and spec.timing.n_steps == timing.n_steps
    ):
        raise ConfigError(
            f"the run spec's timing ({spec.timing.dt_s!r} s x {spec.timing.n_steps}) is not the "
            f"loop's ({timing.dt_s!r} s x {timing.n_steps})"
        )
    dt, n = timing.dt_s, timing.n_steps
    n_batch = np.shape(x0)[0] if np.ndim(x0) == 2 else 1
    robot = plant.robot
    extra = 0 if robot is None else extra_floats(robot.n_arm, robot.n_rotors)
    needed = log_memory_bytes(n, n_batch, timing.log_every, extra)
    if needed > LOG_MEMORY_LIMIT_BYTES:
        raise RunTooLarge(
            f"duration_s = {timing.duration_s:g} s at control_rate_hz = {1.0 / dt:g} Hz "
            f"({n} steps x {n_batch} batch members): the logs would need about "
            f"{needed / 2**30:.3g} GiB, above the limit of {LOG_MEMORY_LIMIT_BYTES / 2**30:g} "
            "GiB; shorten duration_s, lower control_rate_hz or log every n-th sample"
        )
    if engine not in ENGINES:
        raise ConfigError(f"engine = {engine!r}; valid engines: {', '.join(ENGINES)}")
    g = plant.nominal.input_gain
    state = plant.initial_state(x0, v0)
    x1, x2 = plant.channels(state)
    z0 = x1[:, 2].copy()
    target = np.broadcast_to(np.asarray(target, float), x1.shape).copy()
    f = plant.nominal.drift(x2)
    obs_state = observer.init_state(x2, f, g)
    law_state = law.start(x1, x2, target)
    log = _Log(n // timing.log_every + 1, x1.shape[0])
    parts = rotorcraft = None
    if engine != "python":
        parts = compiled_parts(plant, law, observer, law_state, obs_state, timing.timing)
        if parts is None and plant.robot is not None:
            from aero_pin.sim.rotorcraft_driver import rotorcraft_parts

            rotorcraft = rotorcraft_parts(plant, law, observer, law_state, obs_state, timing.timing)
        if parts is None and rotorcraft is None and engine == "compiled":
            raise ConfigError(
                f"engine = 'compiled': plant {plant.name!r}, law {law.name!r} and observer "
                f"{observer.name!r} have no compiled form; use engine = 'auto' or 'python'"
            )

    def check(x1, x2, t):
        return _outside_envelope(x1, x2, z0, t)

    if parts is not None:
        signals = {"x1": x1.copy(), "x2": x2.copy(), "f": f}
        signals["u_prev"], signals["gamma_hat"] = np.zeros_like(x1), np.zeros_like(x1)
        status, log.count = run_compiled(
            plant,
            parts,
            signals,
            target,
            timing,
            log,
            check,
            CHECK_EVERY,
        )
    elif rotorcraft is not None:
        from aero_pin.sim.rotorcraft_driver import run_rotorcraft

        status, log.count = run_rotorcraft(
            plant,
            rotorcraft,
            state,
            target,
            timing,
            log,
            check,
            CHECK_EVERY,
        )
    else:
        status = _python_loop(
            plant, law, observer, state, obs_state, law_state, target, timing, log, z0, f
        )
    kept = log.last_finite()
    if kept < log.count and status == "ok":
        status = f"diverged: non-finite values from t = {kept * timing.log_every * dt:.6g} s"
    result = SimResult(
        t_s=np.arange(kept) * (timing.log_every * dt),
        target=target,
        complete=status == "ok",
        status=status,
        metadata=dict(metadata or {}),
        extra=log.extra_arrays(kept),
        spec=spec,
        **log.arrays(kept),
    )
    if not result.complete:
        raise SimulationDiverged(f"simulation {status}; kept {kept} samples", partial=result)
    return result
