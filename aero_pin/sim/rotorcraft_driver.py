"""The compiled rotorcraft closed loop: a rotorcraft plant, a compiled cascade and observer.

:func:`aero_pin.sim.loop.run_closed_loop` hands a run here when :func:`rotorcraft_parts`
finds compiled forms for every part, each part saying so itself: a rotorcraft plant whose
period runs compiled (``runs_compiled``), a :class:`~aero_pin.control.cascade.CascadeLaw`
whose channel law has a kernel (:func:`aero_pin.control.law.has_kernel_law`), any
feed-forward (called at a pause of the generator), and an observer with a kernel
(:meth:`kernel_form`).

The loop runs the plant's :class:`~aero_pin.plants.period.PeriodRunner` one chunk of the
plant's stage tables at a time (500 samples: the chunks
:meth:`aero_pin.plants.time_table.StageTable.stages` reads, so the time-only inputs are the
same numbers as one period at a time). The plant makes its own Pinocchio calls at the
generator's pauses; this module answers the loop's: the law's feed-forward and the
envelope check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aero_pin import interrupts
from aero_pin.control.cascade import CascadeKernel
from aero_pin.control.fault_detection import KnownEffectiveness
from aero_pin.control.feedforward import FeedForward
from aero_pin.kernels import loop_layout as layout
from aero_pin.kernels import rotorcraft_generator as kernels
from aero_pin.plants.period import LawBlock, ObserverBlock, PeriodRunner
from aero_pin.plants.rotorcraft import RotorcraftPlant
from aero_pin.sim.timing_check import check_timings
from aero_pin.timing import Timing


@dataclass(frozen=True)
class RotorcraftParts:
    """What the kernels need from the law and the observer (as
    :class:`aero_pin.sim.compiled.CompiledParts`), plus the cascade's constants, the
    filter's initial state (3, N, 2), the law's feed-forward (called between pauses) and
    the effectiveness its allocation knows (None: the least-norm allocation)."""

    law_code: int
    law_params: np.ndarray
    cascade_constants: np.ndarray
    reference: np.ndarray
    told: np.ndarray
    obs_code: int
    obs_constants: np.ndarray
    obs_state: np.ndarray
    feedforward: FeedForward
    known: KnownEffectiveness | None = None


def rotorcraft_parts(plant, law, observer, law_state, obs_state, timing: Timing):
    """The kernels' inputs if plant, law and observer all have compiled forms, else None.

    Raises:
        ConfigError: a part was built for another timing than ``timing``, the run's
            (:func:`~aero_pin.sim.timing_check.check_timings`).
    """
    check_timings(timing, plant, law, observer)
    if not isinstance(plant, RotorcraftPlant) or not plant.runs_compiled:
        return None
    form = law.kernel_form(law_state)
    if not isinstance(form, CascadeKernel):
        return None
    obs = observer.kernel_form(obs_state, timing, form.reference.shape[1])
    if obs is None:
        return None
    obs_code, obs_constants, obs_packed = obs
    return RotorcraftParts(
        form.law_code, form.params, form.constants, form.reference, form.told, obs_code,
        obs_constants, obs_packed, law.feedforward, form.known,
    )  # fmt: skip


def run_rotorcraft(
    plant, parts: RotorcraftParts, state, target, timing, log, check, check_every: int
) -> tuple[str, int]:
    """Run the loop; returns ``(status, samples logged)``.

    Args:
        plant: a rotorcraft plant whose period runs compiled. parts: from
            :func:`rotorcraft_parts`.
        state: the initial ``(Q, V)``. target: set-points (N, 6).
        timing: the loop timing. log: the loop's preallocated log (its ``extra`` signals
            are added here). check: ``check(x1, x2, t_s)`` -> "" inside the envelope, else
            the reason. check_every: samples between two checks (after the step of every
            sample k with ``k % check_every == 0``, as the Python loop).
    """
    n_batch = state[1].shape[0]
    n, every = timing.n_steps, timing.log_every
    law = LawBlock(
        parts.law_code, parts.law_params, parts.cascade_constants, parts.reference,
        not parts.feedforward.adds_nothing, parts.told, parts.known,
    )  # fmt: skip
    observer = ObserverBlock(parts.obs_code, parts.obs_constants, parts.obs_state)
    runner = PeriodRunner(plant, n_batch, law, observer, log.buffer)
    for name, where in runner.columns.items():
        log.extra[name] = runner.data.log_extra[:, :, where]
    sig, ints = runner.data.sig, runner.ints
    sig[layout.TARGET] = target
    feedforward = parts.feedforward
    status = ""
    X1, X2, W_FF, FF_ON = layout.X1, layout.X2, layout.W_FF, layout.FF_ON
    seen = int(ints[layout.MEAS])  # the rows the law sees (measured with sensing)

    def loop_event(event: int, k: int) -> bool:
        nonlocal status
        if event == kernels.FEEDFORWARD:  # the law's own call, at its sample k
            w = feedforward(k, sig[seen], sig[seen + 1])
            ints[FF_ON] = w is not None
            if w is not None:
                sig[W_FF] = w
            return False
        interrupts.raise_if_received()  # CHECK
        status = check(sig[X1], sig[X2], k * timing.dt_s)
        return bool(status)

    runner.start(tuple(np.asarray(part, dtype=float) for part in state), 0)
    k0 = 0
    while k0 <= n and not status:
        chunk = runner.chunks.at(k0)
        k_stop = min(n + 1, k0 + chunk.arm.shape[0])
        if runner.run(k_stop, n, every, 0, check_every, chunk, loop_event):
            break
        k0 = k_stop
    k = runner.k
    count = (k - 1) // every + 1 if status else n // every + 1
    return status or "ok", count
