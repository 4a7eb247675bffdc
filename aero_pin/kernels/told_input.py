"""What the cascade tells its observer when it models its vehicle: the told-input record.

What the observer is told (:mod:`aero_pin.control.vehicle_model` states the model): with no
vehicle model, the virtual inputs of the commanded thrusts (the cascade's last step,
:func:`aero_pin.kernels.cascade.finish_batch`); with one, those of the thrusts the rotors are
modelled to make over the period (a first-order lag from the command, with its up and down
time constants, averaged over the period), ``d`` periods back (the sensing delay), so that
the input the observer integrates is the one the measurement it is given reflects.

The model's constants are the cascade's constant block's row
:data:`aero_pin.kernels.cascade.VEHICLE` (:func:`vehicle_row`, its columns :data:`MODEL_ON`
.. :data:`DELAY`); its state is the told-input record (:func:`told_slots` rows), advanced
once a sample by :func:`told_into`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from aero_pin.exceptions import DimensionError
from aero_pin.kernels.cascade import VEHICLE, check_rows, rotor_count, virtual_input_at

MODEL_ON = 0
DECAY = 1
DELAY = 2
"""Columns of the vehicle row: 1.0 when the cascade has a vehicle model (else 0.0), the
modelled input's decay over one period ``exp(-dt / tau)`` (0: no lag), and the sensing delay
in periods ``d``."""


def vehicle_row(time_constant_s: float, delay_periods: int, dt_s: float) -> np.ndarray:
    """The vehicle row's values (:data:`MODEL_ON` ..) for an actuator time constant [s]
    (0: the input as commanded) and a delay of ``delay_periods`` control periods."""
    row = np.zeros(3)
    row[MODEL_ON], row[DELAY] = 1.0, float(delay_periods)
    row[DECAY] = math.exp(-dt_s / time_constant_s) if time_constant_s > 0 else 0.0
    return row


def told_slots(c: np.ndarray) -> int:
    """Rows of a cascade's told-input record (:func:`told_into`): one for the modelled input,
    then ``d + 1`` for the delay line."""
    return 2 + int(c[VEHICLE, DELAY])


@njit(cache=True)
def told_into(c, k, has_w, w, x1, thrusts, told, out, known=None):
    """What the observer is told after sample ``k`` (module docstring), into ``out`` (N, 6).

    The virtual inputs of the commanded ``thrusts`` (N, n) [N] (plus the feed-forward ``w``
    (N, 6) when ``has_w``) pass a first-order lag per channel, exact over the period with the
    command held (``y <- u + (y - u) exp(-dt / tau)``, its value at the period's end, started
    at the command at ``k == 0``), then a delay line of ``d`` periods.

    With the fault-aware allocation, the thrusts are those it counts on (the commands times
    the known effectiveness ``known`` (n,),
    :func:`aero_pin.kernels.cascade.virtual_input_at`).

    Args:
        c: the constant block, its :data:`VEHICLE` row set.
        told: the record (:func:`told_slots`, N, 6), advanced in place: row 0 the modelled
            input, rows 1 .. d + 1 the delay line, sample ``j`` in row ``1 + j mod (d + 1)``
            (all of it filled with sample 0's at ``k == 0``).
    """
    n = x1.shape[0]
    check_rows(thrusts, n, rotor_count(c))
    check_rows(out, n, 6)
    delay = int(c[VEHICLE, DELAY])
    slots = delay + 1
    if told.shape[0] != 1 + slots or told.shape[1] != n or told.shape[2] != 6:
        raise DimensionError("the told-input record must be (d + 2, N, 6)")
    decay = c[VEHICLE, DECAY]
    command = np.empty(6)
    for b in range(n):
        virtual_input_at(c, b, has_w, w, x1, thrusts, command, known)
        model = told[0, b]
        for i in range(6):
            old = command[i] if k == 0 else model[i]
            model[i] = command[i] + (old - command[i]) * decay
        row = told[1 + k % slots, b]
        for i in range(6):
            row[i] = model[i]
        if k == 0:
            for j in range(slots):
                for i in range(6):
                    told[1 + j, b, i] = model[i]
        oldest = told[1 + (k + 1) % slots, b]  # sample k - d (the row just written if d = 0)
        for i in range(6):
            out[b, i] = oldest[i]
