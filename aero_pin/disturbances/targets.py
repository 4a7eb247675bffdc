"""The explicit mapping between channel faults and rotor faults, and between rotor counts
(docs/design.md 3.1).

A plant takes its effectiveness on one side: the ``paper`` plant on its six channels, the
rotorcraft plants on their n rotors. A schedule given for the other side, or with another
number of entries than the plant has inputs, converts only when all its entries agree at
every time (then it is the same schedule on both sides: a uniform loss scales the whole
wrench either way, whatever the rotor count). Anything else is refused before the run, with
the time and values where the entries first differ.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from aero_pin.disturbances.additive import FaultModel, FaultTarget
from aero_pin.exceptions import ConfigError
from aero_pin.timing import Timing

GRID_POINTS = 4097
"""Times spread over the run at which a converted schedule is checked."""


def uniform_mismatch(values: np.ndarray) -> int | None:
    """Index of the first row of ``values`` (T, n) whose entries differ, None if none do."""
    differs = np.any(values != values[:, :1], axis=1)
    return int(np.argmax(differs)) if differs.any() else None


def rotors_from_channels(values: np.ndarray, n_rotors: int | None = None) -> np.ndarray | None:
    """The rotor effectiveness (T, n_rotors) equivalent to a channel effectiveness (T, 6): the
    same value on every rotor when all six channels agree at every time, None when no rotor
    fault is equivalent. ``n_rotors`` defaults to the entries given. (The conversion from
    rotors to channels is the same function with ``n_rotors = 6``.)"""
    values = np.asarray(values, dtype=float)
    if uniform_mismatch(values) is not None:
        return None
    width = values.shape[1] if n_rotors is None else n_rotors
    return np.repeat(values[:, :1], width, axis=1)


def _check_times(fault: FaultModel, timing: Timing) -> np.ndarray:
    """``GRID_POINTS`` times spread over the run, every time the schedule changes abruptly
    and half a period after each (schedules are steps and sinusoids: a difference between
    entries shows on that grid)."""
    changes = [t for times in fault.schedule.change_times() for t in times]
    t = np.linspace(0.0, timing.duration_s, GRID_POINTS)
    t = np.unique(np.concatenate((t, changes, np.add(changes, 0.5 * timing.dt_s))))
    return t[(t >= 0.0) & (t <= timing.duration_s)]


def effectiveness_for(
    fault: FaultModel, plant_takes: FaultTarget, inputs: int, timing: Timing, plant: str
) -> Callable[[float | np.ndarray], np.ndarray] | None:
    """rho as the plant applies it: ``t -> (inputs,)`` (``t.shape + (inputs,)`` for an array
    of times), or None when the fault does not scale the input.

    The fault's own schedule when it acts on the plant's side with one entry per input;
    otherwise, when its entries agree at every time, the same value on each of the plant's
    ``inputs`` entries.

    Args:
        fault: the fault model (schedule, reading, target).
        plant_takes: the side the plant applies effectiveness on.
        inputs: the plant's inputs on that side (6 channels, or its rotor count).
        timing: the run's timing (the times the entries are compared at).
        plant: the plant's name, for the message.

    Raises:
        ConfigError: the schedule needs a conversion and its entries differ.
    """
    if not fault.scales_input:
        return None
    entries = fault.schedule.entries
    if fault.acts_on is plant_takes and entries == inputs:
        return fault.effectiveness
    t = _check_times(fault, timing)
    values = np.asarray(fault.schedule(t), dtype=float).reshape(t.size, -1)
    bad = uniform_mismatch(values)
    if bad is not None:
        row = ", ".join(f"{v:g}" for v in values[bad])
        side = plant_takes.value[:-1]
        if fault.acts_on is plant_takes:
            raise ConfigError(
                f"the fault lists {entries} {fault.acts_on.value} but the {plant} plant has "
                f"{inputs} (at t = {t[bad]:g} s the entries are {row}); give one number or "
                f"{inputs} entries, one per {side}"
            )
        raise ConfigError(
            f"the fault acts on {fault.acts_on.value} with entries that differ "
            f"(at t = {t[bad]:g} s: {row}); the {plant} plant applies effectiveness per "
            f"{side} and only a fault equal on all its entries converts; set "
            f"[fault] acts_on = {plant_takes.value!r} or use a uniform schedule"
        )
    if entries == inputs:
        return fault.effectiveness
    schedule = fault.effectiveness

    def uniform(t_s: float | np.ndarray) -> np.ndarray:
        rho = np.asarray(schedule(t_s), dtype=float)
        return np.repeat(rho[..., :1], inputs, axis=-1)

    return uniform
