"""The motor-lag study's verdicts, table and conclusion, from made-up rows (the runs
themselves are the vehicle plant's, tested in tests/test_vehicle.py)."""

from __future__ import annotations

import re

from aero_pin.analysis.motor_lag import (
    HELD_MRAD,
    LAGS_S,
    WINDOWS_S,
    conclusion,
    lag_label,
    study_specs,
    table_markdown,
    verdict,
)


def _entry(p2p=None, lost_at=None):
    lost = lost_at is not None
    return {
        "complete": not lost,
        "status": "diverged: the vehicle tilted 95 deg" if lost else "ok",
        "lost_at_s": lost_at,
        "pitch_p2p_mrad": None if lost else p2p,
        "final_position_error_m": None if lost else 1e-3,
    }


def _row(lag, hover, exp1):
    return {"lag": lag_label(lag), "lag_s": lag, "hover-swing": hover, "paper-exp1": exp1}


ROWS = [
    _row(None, _entry(0.04), _entry(4.0)),
    _row((0.0125, 0.0125), _entry(2.0), _entry(6.0)),
    _row((0.0125, 0.025), _entry(4.3), _entry(6.3)),
    _row((0.025, 0.025), _entry(8.6), _entry(20.0)),
    _row((0.04, 0.04), _entry(1200.0), _entry(150.0)),
    _row((0.05, 0.05), _entry(lost_at=7.0), _entry(lost_at=3.9)),
]


def test_each_lag_gets_its_verdict_from_its_numbers():
    assert [verdict(r) for r in ROWS[1:]] == ["held", "held", "held", "limit cycle", "lost"]
    assert HELD_MRAD == 10.0


def test_the_conclusion_names_the_longest_held_lag_and_the_first_lost_one():
    text = conclusion(ROWS)
    assert "up to a rotor time constant of 25 ms (8.6 mrad)" in text
    assert "oscillation at 40 ms (1.2e+03 mrad)" in text
    assert "From 50 ms on it loses the vehicle (hover-swing: diverged" in text


def test_a_lost_run_shows_when_it_was_lost_and_no_number():
    table = table_markdown(ROWS)
    last = table.splitlines()[-1]
    assert last == "| 50 ms | lost at 7.00 s | lost at 3.90 s | lost at 3.90 s |"
    assert not re.search(r"\| *\|", table)  # no empty cell
    assert "None" not in table and "nan" not in table


def test_the_study_flies_every_lag_in_both_scenarios_on_the_vehicle():
    planned = study_specs()
    assert len(planned) == len(LAGS_S) * len(WINDOWS_S)
    assert {spec.plant for _, _, spec in planned} == {"vehicle"}
    lags = {lag: spec.scenario.rotor_dynamics for _, lag, spec in planned}
    assert lags[None] is None
    assert lags[(0.0125, 0.025)].time_constant_down_s == 0.025
