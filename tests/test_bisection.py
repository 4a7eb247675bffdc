"""The bisection on synthetic survival functions with known thresholds."""

from __future__ import annotations

import pytest

from aero_pin.exceptions import ConfigError, InputTypeError
from aero_pin.sweep.bisection import bisect_threshold, steps_for_tolerance


def below(threshold, calls=None):
    def survives(values):
        if calls is not None:
            calls.append(list(values))
        return [v <= threshold for v in values]

    return survives


@pytest.mark.parametrize("threshold", [0.0123, 0.5, 0.73, 0.999])
def test_returns_the_threshold_to_its_tolerance(threshold):
    bracket = bisect_threshold(below(threshold), 0.0, 1.0, tolerance=1e-6)
    assert bracket["survived"] <= threshold < bracket["failed"]
    assert bracket["failed"] - bracket["survived"] <= 1e-6


def test_a_coarse_bracket_contains_the_fine_one():
    for threshold in (0.01, 0.2, 0.33, 0.61, 0.9):
        coarse = bisect_threshold(below(threshold), 0.0, 1.0, steps=3)
        fine = bisect_threshold(below(threshold), 0.0, 1.0, steps=20)
        assert coarse["survived"] <= fine["survived"] <= fine["failed"] <= coarse["failed"]
        assert coarse["failed"] - coarse["survived"] == pytest.approx(1.0 / 2**3)


def test_each_step_is_one_batch_and_the_ends_come_first():
    calls: list[list[float]] = []
    bisect_threshold(below(0.3, calls), 0.0, 1.0, steps=4)
    assert calls[0] == [0.0, 1.0]
    assert calls[1:] == [[0.5], [0.25], [0.375], [0.3125]]


def test_whole_range_survived_and_lower_end_failed():
    assert bisect_threshold(below(2.0), 0.0, 1.0, steps=5) == {"survived": 1.0, "failed": None}
    assert bisect_threshold(below(-1.0), 0.0, 1.0, steps=5) == {"survived": None, "failed": 0.0}


def test_decreasing_factor_reads_the_same_way():
    """Larger is safer: survived above 0.4, failed below it."""
    bracket = bisect_threshold(
        lambda vs: [v >= 0.4 for v in vs], 0.0, 1.0, tolerance=1e-4, increasing=False
    )
    assert bracket["failed"] < 0.4 <= bracket["survived"]
    assert bracket["survived"] - bracket["failed"] <= 1e-4


def test_steps_for_tolerance():
    assert steps_for_tolerance(0.0, 1.0, 1.0 / 64) == 6
    assert steps_for_tolerance(0.0, 0.3, 1.0) == 0


def test_bad_input_gets_one_line_errors():
    with pytest.raises(ConfigError, match=r"need finite lo < hi"):
        bisect_threshold(below(0.5), 1.0, 0.0, steps=3)
    with pytest.raises(ConfigError, match=r"either steps or tolerance"):
        bisect_threshold(below(0.5), 0.0, 1.0)
    with pytest.raises(ConfigError, match=r"steps = 99; need an integer in 0..60"):
        bisect_threshold(below(0.5), 0.0, 1.0, steps=99)
    with pytest.raises(ConfigError, match=r"tolerance = 0; need a finite value > 0"):
        bisect_threshold(below(0.5), 0.0, 1.0, tolerance=0)
    with pytest.raises(InputTypeError, match=r"returned 1 answers for 2 values"):
        bisect_threshold(lambda vs: [True], 0.0, 1.0, steps=3)
