"""The compiled closed loop: the paper plant, a built-in law and observer, in one kernel.

:func:`aero_pin.sim.loop.run_closed_loop` hands a run here when every part has a compiled
form (:func:`compiled_parts`): the paper plant, a channel law without feed-forward around
the NFTSMC or the SMC, and any built-in observer. The kernel
(:func:`aero_pin.kernels.paper_loop.run_block`) then runs a block of samples per call, the
members in parallel; between blocks this module tabulates the next block's time-only
inputs and checks the flight envelope at the same samples as the Python loop, so the two
paths stop at the same sample and log the same numbers (tested bit for bit).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from aero_pin import interrupts
from aero_pin.control.law import ChannelKernel
from aero_pin.kernels.paper_loop import run_block, run_block_serial
from aero_pin.plants.paper import PaperPlant
from aero_pin.sim.timing_check import check_timings
from aero_pin.timing import Timing


@dataclass(frozen=True)
class CompiledParts:
    """What the kernel needs from the law and the observer.

    Attributes:
        law_code, law_params: the law's code and (N, rows, 6) parameter block.
        obs_code, obs_constants, obs_state: the observer's code, constant vector and initial
            (N, rows, 6) state block.
    """

    law_code: int
    law_params: np.ndarray
    obs_code: int
    obs_constants: np.ndarray
    obs_state: np.ndarray


def compiled_parts(
    plant, law, observer, law_state, obs_state, timing: Timing
) -> CompiledParts | None:
    """The kernel's inputs if plant, law and observer all have compiled forms, else None.

    Each part says itself whether it has one (``plant.runs_compiled``,
    ``law.kernel_form``, ``observer.kernel_form``): a subclass that replaces a method its
    compiled form implements says no, and runs in the Python loop, which calls it.

    Raises:
        ConfigError: a part was built for another timing than ``timing``, the run's
            (:func:`~aero_pin.sim.timing_check.check_timings`).
    """
    check_timings(timing, plant, law, observer)
    if not isinstance(plant, PaperPlant) or not plant.runs_compiled:
        return None
    form = law.kernel_form(law_state)
    if not isinstance(form, ChannelKernel):
        return None
    obs = observer.kernel_form(obs_state, timing, form.params.shape[0])
    if obs is None:
        return None
    return CompiledParts(form.law_code, np.ascontiguousarray(form.params), *obs)


def block_ends(n_steps: int, check_every: int) -> list[tuple[int, int]]:
    """The blocks ``(k_first, k_last)`` of a run: each ends at a sample where the envelope is
    checked (``k % check_every == 0``) or at the last sample ``n_steps``."""
    blocks, first = [], 0
    while first <= n_steps:
        last = min(n_steps, (first // check_every + 1) * check_every if first else 0)
        blocks.append((first, last))
        first = last + 1
    return blocks


def run_compiled(
    plant, parts: CompiledParts, signals: dict, target, timing, log, check, check_every: int
) -> tuple[str, int]:
    """Run the loop in the kernel; returns ``(status, samples logged)``.

    Args:
        plant: the paper plant. parts: from :func:`compiled_parts`.
        signals: the carried (N, 6) arrays ``x1, x2, f, u_prev, gamma_hat`` (advanced).
        target: (N, 6). timing: the loop timing. log: the loop's preallocated log.
        check: ``check(x1, x2, t_s)`` -> "" inside the envelope, else the reason.
        check_every: samples between two checks (after the step of every sample k with
            ``k % check_every == 0``, as the Python loop).
    """
    x1 = signals["x1"]
    n_batch = x1.shape[0]
    dt, n, every = timing.dt_s, timing.n_steps, timing.log_every
    nominal = plant.nominal
    gain = np.ascontiguousarray(nominal.input_gain, dtype=float)
    gyro = np.ascontiguousarray(nominal.gyro_coeff, dtype=float)
    parallel = n_batch > 1 and threading.current_thread() is threading.main_thread()
    kernel = run_block if parallel else run_block_serial
    status, k_last = "ok", n
    for k_first, k_last in block_ends(n, check_every):
        forcing, rho, additive = plant.kernel_tables(k_first, k_last - k_first + 1, n_batch)
        kernel(
            k_first,
            k_last,
            n,
            every,
            dt,
            gain,
            gyro,
            float(nominal.gravity_m_s2),
            parts.law_code,
            parts.law_params,
            parts.obs_code,
            parts.obs_constants,
            parts.obs_state,
            target,
            x1,
            signals["x2"],
            signals["f"],
            signals["u_prev"],
            signals["gamma_hat"],
            forcing,
            rho,
            additive,
            log.buffer,
        )
        if k_last < n and k_last % check_every == 0:
            interrupts.raise_if_received()
            status = check(x1, signals["x2"], (k_last + 1) * dt)
            if status:
                break
    return status or "ok", k_last // every + 1
