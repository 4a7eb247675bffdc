"""The motor-lag study's verdicts, table and conclusion, from made-up rows (the runs
themselves are the vehicle plant's, tested in tests/test_vehicle.py)."""

from __future__ import annotations

import re

import pytest

from aero_pin.analysis.motor_lag import (
    CASES,
    HELD_MRAD,
    WINDOWS_S,
    conclusion,
    lag_label,
    rule_of,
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


def _row(lag, hover, exp1, delay=0.0):
    return {
        "lag": lag_label(lag, delay), "lag_s": lag, "delay_s": delay, "hover-swing": hover,
        "paper-exp1": exp1,
    }  # fmt: skip


ROWS = [
    _row(None, _entry(0.04), _entry(4.0)),
    _row((0.0125, 0.0125), _entry(2.0), _entry(6.0)),
    _row((0.0125, 0.025), _entry(4.3), _entry(6.3)),
    _row((0.025, 0.025), _entry(8.6), _entry(20.0)),
    _row((0.04, 0.04), _entry(1200.0), _entry(150.0)),
    _row((0.05, 0.05), _entry(lost_at=7.0), _entry(lost_at=3.9)),
    _row(None, _entry(5.3), _entry(8.1), 0.02),
]


def test_each_lag_gets_its_verdict_from_its_numbers():
    verdicts = [verdict(r) for r in ROWS[1:]]
    assert verdicts == ["held", "held", "held", "limit cycle", "lost", "held"]
    assert HELD_MRAD == 10.0


def test_the_conclusion_names_the_longest_held_lag_and_the_first_lost_one():
    text = conclusion(ROWS)
    assert "up to a rotor time constant of 25 ms (8.6 mrad)" in text
    assert "oscillation at 40 ms (1.2e+03 mrad)" in text
    assert "From 50 ms on it loses the vehicle (hover-swing: diverged" in text
    assert "With none, delay 20 ms: held (5.3 mrad in hover)." in text


def test_a_lost_run_shows_when_it_was_lost_and_no_number():
    table = table_markdown(ROWS)
    last = table.splitlines()[-2]
    assert last == "| 50 ms | n/a | lost at 7.00 s | lost at 3.90 s | lost at 3.90 s |"
    assert not re.search(r"\| *\|", table)  # no empty cell
    assert "None" not in table and "nan" not in table


def test_the_study_flies_every_lag_in_both_scenarios_on_the_vehicle():
    planned = study_specs()
    assert len(planned) == len(CASES) * len(WINDOWS_S)
    assert {spec.plant for *_, spec in planned} == {"vehicle"}
    flown = {(lag, delay): spec.scenario for _, lag, delay, spec in planned}
    assert flown[(None, 0.0)].rotor_dynamics is None and flown[(None, 0.0)].sensing is None
    assert flown[((0.0125, 0.025), 0.0)].rotor_dynamics.time_constant_down_s == 0.025
    assert flown[((0.05, 0.05), 0.01)].sensing.delay_s == 0.01


def test_each_case_carries_what_the_vehicle_rule_made_of_it(robot):
    planned = {(lag, delay): spec for name, lag, delay, spec in study_specs(robot)}
    ideal = rule_of(planned[(None, 0.0)], robot)
    assert ideal == {"time_scale": 1.0, "phase_margin_deg": 90.0, "holds": True}
    px4_like = rule_of(planned[((0.05, 0.05), 0.01)], robot)
    assert px4_like["holds"] and 0.5 < px4_like["time_scale"] < 1.0
    assert px4_like["phase_margin_deg"] == pytest.approx(45.0, abs=1e-6)
    assert px4_like["unscaled_phase_margin_deg"] < 45.0
    slowest = rule_of(planned[((0.15, 0.15), 0.0)], robot)
    assert not slowest["holds"] and slowest["time_scale"] == 0.5
    row = _row((0.15, 0.15), _entry(4.0), _entry(6.0)) | {"rule": slowest}
    assert "below the rule's 45 deg" in table_markdown([row])
    assert "cannot keep its margin at 150 ms" in conclusion([ROWS[0], row])
