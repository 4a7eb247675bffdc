"""Bisection on a monotone survival function: the largest value of a factor that is survived.

The survival function is given as a batch evaluator, ``survives(values) -> [bool, ...]``,
so that one step can send many runs at once (a study evaluates a step's seeded runs on Dask
and answers ``True`` for a value when its criterion over the seeds holds). It is assumed
monotone: survived below a threshold, failed above it (``increasing=False`` reverses the
factor, for factors where larger is safer).

The answer is a bracket ``{"survived": a, "failed": b}``:

- ``failed`` is None when the upper end of the range is survived (the whole range holds;
  ``survived`` is then the upper end);
- ``survived`` is None when even the lower end fails (``failed`` is then the lower end);
- otherwise ``a`` survived, ``b`` failed, ``|b - a|`` at most the tolerance, or after
  ``steps`` halvings ``(hi - lo) / 2**steps``.

Both ends are evaluated first, in one batch; each later step evaluates one midpoint (a
batch of one value: the caller's seeds make the batch of runs).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from aero_pin.exceptions import ConfigError, InputTypeError

Survives = Callable[[list[float]], Sequence[bool]]
"""A batch evaluator: values of the factor -> whether each was survived."""

Bracket = dict[str, float | None]
"""``{"survived": a, "failed": b}``; see the module docstring for None."""

MAX_STEPS = 60
"""More halvings than float64 can resolve on a unit range; refused beyond it."""


def _ask(survives: Survives, values: list[float]) -> list[bool]:
    answers = list(survives(values))
    if len(answers) != len(values):
        raise InputTypeError(
            f"the survival function returned {len(answers)} answers for {len(values)} values; "
            "need one bool per value"
        )
    return [bool(a) for a in answers]


def steps_for_tolerance(lo: float, hi: float, tolerance: float) -> int:
    """Halvings needed for a bracket of at most ``tolerance`` (same unit as the factor)."""
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise ConfigError(f"tolerance = {tolerance!r}; need a finite value > 0")
    return max(0, math.ceil(math.log2((hi - lo) / tolerance)))


def bisect_threshold(
    survives: Survives,
    lo: float,
    hi: float,
    steps: int | None = None,
    tolerance: float | None = None,
    increasing: bool = True,
) -> Bracket:
    """The bracket of the survival threshold of a factor on ``[lo, hi]``.

    Args:
        survives: batch evaluator (module docstring).
        lo, hi: the factor's range, ``lo < hi``, in its own unit.
        steps: number of halvings after the two ends (give this or ``tolerance``).
        tolerance: the largest bracket width wanted (same unit); gives the steps.
        increasing: True when larger values are harder (survived below the threshold);
            False when smaller values are harder (the bracket then reads the same way:
            ``survived`` is the smallest value survived, ``failed`` the largest failed).

    Raises:
        ConfigError: a range not ordered or not finite, both or neither of ``steps`` and
            ``tolerance``, steps outside 0..:data:`MAX_STEPS`.
        InputTypeError: the survival function answers another number of values.
    """
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ConfigError(f"range [{lo!r}, {hi!r}]; need finite lo < hi")
    if (steps is None) == (tolerance is None):
        raise ConfigError("give either steps or tolerance to bisect_threshold, not both or neither")
    n_steps = steps_for_tolerance(lo, hi, tolerance) if tolerance is not None else steps
    if not isinstance(n_steps, int) or not 0 <= n_steps <= MAX_STEPS:
        raise ConfigError(f"steps = {n_steps!r}; need an integer in 0..{MAX_STEPS}")
    easy, hard = (lo, hi) if increasing else (hi, lo)
    easy_ok, hard_ok = _ask(survives, [easy, hard])
    if hard_ok:
        return {"survived": hard, "failed": None}
    if not easy_ok:
        return {"survived": None, "failed": easy}
    good, bad = easy, hard
    for _ in range(n_steps):
        mid = 0.5 * (good + bad)
        if mid in (good, bad):  # float resolution reached
            break
        (ok,) = _ask(survives, [mid])
        good, bad = (mid, bad) if ok else (good, mid)
    return {"survived": good, "failed": bad}
