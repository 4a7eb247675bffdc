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
batch of one value: the caller's seeds make the batch of runs). :func:`bisection` is the same
as a generator, for a caller that advances many bisections in step (a study sends every
bisection's next value to its workers at once).

On a grid (``grid``: a factor that only takes the values ``lo + k grid``, such as a delay of
whole control periods) the midpoint is the grid point ``floor((k_good + k_bad) / 2)`` and the
bisection stops when the bracket is one grid step wide.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator, Sequence

from aero_pin.exceptions import ConfigError, InputTypeError

Survives = Callable[[list[float]], Sequence[bool]]
"""A batch evaluator: values of the factor -> whether each was survived."""

Bracket = dict[str, float | None]
"""``{"survived": a, "failed": b}``; see the module docstring for None."""

MAX_STEPS = 60
"""More halvings than float64 can resolve on a unit range; refused beyond it."""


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
    grid: float | None = None,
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
        grid: the factor's step (same unit), ``hi - lo`` a whole number of them; None: any
            value.

    Raises:
        ConfigError: a range not ordered or not finite, both or neither of ``steps`` and
            ``tolerance``, steps outside 0..:data:`MAX_STEPS`, a grid that does not divide
            the range.
        InputTypeError: the survival function answers another number of values.
    """
    search = bisection(lo, hi, steps, tolerance, increasing, grid)
    values = next(search)
    while True:
        try:
            values = search.send(list(survives(values)))
        except StopIteration as done:
            return done.value


def bisection(
    lo: float,
    hi: float,
    steps: int | None = None,
    tolerance: float | None = None,
    increasing: bool = True,
    grid: float | None = None,
) -> Generator[list[float], Sequence[bool], Bracket]:
    """:func:`bisect_threshold` as a generator: it yields the values to evaluate, is sent one
    bool per value, and returns the bracket (``StopIteration.value``). Arguments and errors:
    :func:`bisect_threshold`."""
    n_steps, points = _plan(lo, hi, steps, tolerance, grid)

    def value(at: float) -> float:
        return at if grid is None else round(lo + int(at) * grid, GRID_DIGITS)

    first, last = (lo, hi) if grid is None else (0, points)
    easy, hard = (first, last) if increasing else (last, first)
    easy_ok, hard_ok = _checked((yield [value(easy), value(hard)]), 2)
    if hard_ok:
        return {"survived": value(hard), "failed": None}
    if not easy_ok:
        return {"survived": None, "failed": value(easy)}
    good, bad = easy, hard
    for _ in range(n_steps):
        mid = 0.5 * (good + bad) if grid is None else (good + bad) // 2
        if mid in (good, bad):  # float resolution, or one grid step, reached
            break
        (ok,) = _checked((yield [value(mid)]), 1)
        good, bad = (mid, bad) if ok else (good, mid)
    return {"survived": value(good), "failed": value(bad)}


GRID_DIGITS = 12
"""Grid values ``lo + k grid`` are rounded to this many decimals (so that 3 periods of 1 ms
read 0.003: a whole number of periods to the sensing's own test)."""


def _checked(answers: Sequence[bool], n: int) -> list[bool]:
    out = [bool(a) for a in answers]
    if len(out) != n:
        raise InputTypeError(
            f"the survival function returned {len(out)} answers for {n} values; "
            "need one bool per value"
        )
    return out


def _plan(
    lo: float, hi: float, steps: int | None, tolerance: float | None, grid: float | None
) -> tuple[int, int]:
    """The number of halvings and, on a grid, its number of steps (0 without one)."""
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ConfigError(f"range [{lo!r}, {hi!r}]; need finite lo < hi")
    if (steps is None) == (tolerance is None):
        raise ConfigError("give either steps or tolerance to bisect_threshold, not both or neither")
    n_steps = steps_for_tolerance(lo, hi, tolerance) if tolerance is not None else steps
    if not isinstance(n_steps, int) or isinstance(n_steps, bool) or not 0 <= n_steps <= MAX_STEPS:
        raise ConfigError(f"steps = {n_steps!r}; need an integer in 0..{MAX_STEPS}")
    if grid is None:
        return n_steps, 0
    if isinstance(grid, bool) or not (
        isinstance(grid, int | float) and math.isfinite(grid) and grid > 0
    ):
        raise ConfigError(f"grid = {grid!r}; need a finite step > 0")
    points = round((hi - lo) / grid)
    if points < 1 or abs(lo + points * grid - hi) > 1e-9 * max(abs(hi), grid):
        raise ConfigError(f"range [{lo!r}, {hi!r}] is not a whole number of grid steps {grid!r}")
    return n_steps, points
