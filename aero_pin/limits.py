"""Sizes checked before any work starts, each against a stated limit.

A number a user types, or a file they were sent, can ask for more than the machine has: a
sweep of 1e12 points, a replay of 1e7 frames per second, a result that inflates from a few
kilobytes to gigabytes. Each such size is checked here, before anything is allocated or
started, and refused with the limit in the message and, where the user may raise it, how.
"""

from __future__ import annotations

import math
from typing import Any

from aero_pin.exceptions import InputTypeError, LimitExceeded, NonFiniteError

MAX_SWEEP_POINTS = 100_000
"""Points a sweep may expand to (``aero-pin sweep --max-points N`` raises it)."""
MAX_BATCH = 100_000
"""Batch members of one benchmark run (``aero-pin bench --batch``)."""
MAX_REPLAY_FRAMES = 200_000
"""Keyframes of one replay: duration [s] x ``--fps`` [1/s]."""
MAX_RESULT_BYTES = 4 * 2**30
"""Decompressed size of a result file's arrays [bytes] (the run-log limit of a run)."""
MAX_DISTANCE_M = 1000.0
"""Largest distance between a scenario's initial position and its target [m]."""


def require_count(value: object, what: str, low: int = 1) -> int:
    """``value`` as an int >= ``low`` (a bool, float or string refused).

    Raises:
        InputTypeError: not an integer; LimitExceeded: below ``low``.
    """
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputTypeError(f"{what} = {value!r}: need an integer >= {low}")
    if value < low:
        raise LimitExceeded(f"{what} = {value}: need an integer >= {low}")
    return value


def require_at_most(value: float, limit: float, what: str, unit: str = "", raise_with: str = ""):
    """Refuse ``value`` above ``limit`` (or not finite), naming both.

    Args:
        value: the size asked for.
        limit: the largest allowed.
        what: what is counted, for the message (``"the sweep's points"``).
        unit: appended to both numbers (``" bytes"``).
        raise_with: what the user can do, if anything (``"--max-points N raises it"``).

    Raises:
        NonFiniteError: ``value`` is NaN or infinite; LimitExceeded: above ``limit``.
    """
    if not math.isfinite(value):
        raise NonFiniteError(f"{what} = {value!r}: need a finite number")
    if value > limit:
        how = f" ({raise_with})" if raise_with else ""
        raise LimitExceeded(
            f"{what} = {value:.6g}{unit} is over the limit of {limit:.6g}{unit}{how}"
        )


def require_npz_size(npz: Any, path: object, limit: int = MAX_RESULT_BYTES) -> None:
    """Refuse an ``.npz`` (an open ``numpy`` NpzFile) whose members decompress to more than
    ``limit`` bytes, from its zip directory, before any member is read (a small file can
    inflate to gigabytes).

    Raises:
        LimitExceeded: naming the size and the limit.
    """
    total = sum(int(info.file_size) for info in npz.zip.infolist())
    require_at_most(total, limit, f"{path}: its arrays' decompressed size", " bytes")
