"""The sweep engine's parts the margins study and the two-factor maps stand on: bisection on a
grid, groups of points decided with as few runs as needed, axes tied to more than one name,
fault envelopes on the vehicle plant, and the maps' grids."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aero_pin.analysis.margins_maps import (
    map_axes,
    map_summary,
    map_text,
    survival_grids,
)
from aero_pin.exceptions import ConfigError, VehicleMarginWarning
from aero_pin.sweep import batch, load_sweep, parse_sweep
from aero_pin.sweep.bisection import bisect_threshold, bisection
from aero_pin.sweep.point_specs import build_point
from aero_pin.sweep.points import PointTask, plan_point
from aero_pin.sweep.store import PointStore

# -- bisection on a grid --------------------------------------------------------------------


@pytest.mark.parametrize("threshold_periods", [0, 1, 7, 31, 63, 64])
def test_grid_bisection_ends_one_period_wide_on_the_grid(threshold_periods):
    """A delay of whole 1 ms periods, survived up to ``threshold_periods``: the bracket is the
    two neighbouring grid values, every value asked lies on the grid."""
    asked = []

    def survives(values):
        asked.extend(values)
        return [round(v / 0.001) <= threshold_periods for v in values]

    bracket = bisect_threshold(survives, 0.0, 0.064, steps=10, grid=0.001)
    if threshold_periods == 64:
        assert bracket == {"survived": 0.064, "failed": None}
    else:
        assert bracket["survived"] == round(threshold_periods * 0.001, 12)
        assert bracket["failed"] == round((threshold_periods + 1) * 0.001, 12)
    assert all(abs(v / 0.001 - round(v / 0.001)) < 1e-9 for v in asked)
    assert len(asked) <= 2 + math.ceil(math.log2(64))


def test_a_grid_that_does_not_divide_the_range_is_refused():
    with pytest.raises(ConfigError, match="not a whole number of grid steps"):
        bisect_threshold(lambda vs: [True] * len(vs), 0.0, 0.0645, steps=3, grid=0.001)


def test_the_generator_and_the_callback_agree():
    search = bisection(0.0, 1.0, steps=5)
    values, answers = next(search), []
    try:
        while True:
            answers.append(values)
            values = search.send([v <= 0.37 for v in values])
    except StopIteration as done:
        bracket = done.value
    assert bracket == bisect_threshold(lambda vs: [v <= 0.37 for v in vs], 0.0, 1.0, steps=5)
    assert answers[0] == [0.0, 1.0]


# -- groups decided with as few points as needed ---------------------------------------------


def _task(key: str) -> PointTask:
    return PointTask(key, 0, "fault-envelope", {}, {"k": key}, (), False, 0.0)


def test_groups_stop_at_their_first_failure_and_share_points(tmp_path, monkeypatch):
    """In process: a group is lost at its first failed point (the rest are not run), a point
    two groups share runs once, and a stored record is reused."""
    outcome = {"a": True, "b": False, "c": True, "d": True}
    ran = []

    def fake(task, versions=None):
        ran.append(task.key)
        return {
            "key": task.key,
            "values": dict(task.values),
            "status": "ok",
            "reason": None,
            "metrics": {"x.survived": outcome[task.key]},
        }

    monkeypatch.setattr(batch, "compute_point", fake)
    store = PointStore(tmp_path)
    store.points_dir.mkdir(parents=True)
    groups = [[_task("a"), _task("b"), _task("c")], [_task("a"), _task("d")]]

    def verdict(record):
        return bool(record["metrics"]["x.survived"])

    counts = batch.BatchCounts()
    assert batch.decide_groups(groups, store, verdict, counts=counts) == [False, True]
    assert ran == ["a", "b", "d"]  # c is never run; a once
    assert counts.computed == 3
    ran.clear()
    again = batch.BatchCounts()
    assert batch.decide_groups(groups, store, verdict, counts=again) == [False, True]
    assert ran == [] and again.reused == 3


# -- axes over scenario tables, tied names, the vehicle plant --------------------------------

BASE = {
    "format": "aero_pin.sweep/1",
    "name": "t",
    "kind": "fault-envelope",
    "base": {"scenario": "paper-exp1", "plants": ["vehicle"], "pairs": ["nftsmc + fto"]},
    "set": {"scenario.duration_s": 2.0, "scenario.fault.schedules": []},
    "study": {"judged_from_s": 0.0},
}


def test_a_tied_axis_sets_every_name_and_the_controller_is_sized_for_the_vehicle():
    doc = {
        **BASE,
        "axes": [
            {
                "name": "scenario.rotor_dynamics.time_constant_up_s",
                "also": ["scenario.rotor_dynamics.time_constant_down_s"],
                "values": [0.02, 0.3],
            },
            {"name": "scenario.sensing.delay_s", "values": [0.0, 0.05]},
        ],
    }
    sweep = parse_sweep(doc)
    points = sweep.points()
    assert len(points) == 4
    with pytest.warns(VehicleMarginWarning, match="phase margin"):  # the rule runs short
        slow = build_point(sweep, points[3], ["vehicle"])
    spec = next(iter(slow.specs.values()))
    lag = spec.scenario.rotor_dynamics
    assert (lag.time_constant_up_s, lag.time_constant_down_s) == (0.3, 0.3)
    assert spec.scenario.sensing.delay_s == 0.05
    # sized as run_spec sizes it for that vehicle: the attitude channels slowed
    from aero_pin.sim.spec import run_spec

    with pytest.warns(VehicleMarginWarning, match="phase margin"):
        direct = run_spec(spec.scenario, "vehicle", "nftsmc", "fto", robot=spec.make_robot())
    assert dict(spec.controller.options) == dict(direct.controller.options)
    fast = next(iter(build_point(sweep, points[0], ["vehicle"]).specs.values()))
    assert dict(fast.controller.options) != dict(spec.controller.options)
    task = plan_point(sweep, points[0])
    assert task.runs[0].label == "vehicle" and task.onset_s is None
    assert task.study["judged_from_s"] == 0.0


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"base": {**BASE["base"], "plants": ["vehicle", "multibody"]}}, "flies one rotorcraft"),
        ({"base": {**BASE["base"], "plants": ["paper"]}}, "flies one rotorcraft"),
        ({"study": {"judged_from_s": -1.0}}, "judged_from_s = -1.0: need a time >= 0"),
    ],
)
def test_fault_envelopes_refuse_what_they_cannot_fly(change, message):
    doc = {**BASE, **change, "axes": [{"name": "scenario.sensing.delay_s", "values": [0.0]}]}
    with pytest.raises(ConfigError, match=message):
        sweep = parse_sweep(doc)
        plan_point(sweep, sweep.points()[0])


def test_a_tied_name_given_twice_is_refused():
    doc = {
        **BASE,
        "axes": [
            {
                "name": "scenario.sensing.delay_s",
                "also": ["scenario.sensing.delay_s"],
                "values": [0.0],
            }
        ],
    }
    with pytest.raises(ConfigError, match="repeats a name"):
        parse_sweep(doc)


def test_the_shipped_maps_plan_their_points():
    for name, n in (("lag-delay-map", 110), ("rotor-loss-lag-map", 1056)):
        sweep = load_sweep(name)
        assert sweep.n_points == n and sweep.plants == ("vehicle",)
        assert map_axes([a.name for a in sweep.axes]) is not None
        task = plan_point(sweep, sweep.points()[0])
        assert "[scenario.rotor_dynamics]" in task.runs[0].spec_toml
    assert map_axes(["fault.rotors", "fault.loss_fraction", "fault.onset_s"]) is None
    assert map_axes([a.name for a in load_sweep("rotor-loss-lag-map").axes]) == (
        "fault.loss_fraction",
        "scenario.rotor_dynamics.time_constant_up_s",
        ("allocation",),
    )
    assert map_axes(["fault.loss_fraction", "allocation"]) is None


# -- the maps ---------------------------------------------------------------------------------


def test_a_map_cell_is_the_worst_rotor_and_the_summary_reads_the_boundary():
    loss, lag = "fault.loss_fraction", "scenario.rotor_dynamics.time_constant_up_s"
    rows = []
    for tau in (0.01, 0.1):
        for x in (0.0, 0.5, 1.0):
            for rotor in ("1", "2"):
                survived = x == 0.0 or (x == 0.5 and (tau == 0.01 or rotor == "1"))
                rows.append(
                    {
                        "status": "ok",
                        "fault.rotors": rotor,
                        loss: x,
                        lag: tau,
                        "nftsmc+fto.survived": survived,
                    }
                )
    xs, ys, grids = survival_grids(rows, loss, lag)
    assert xs == [0.0, 0.5, 1.0] and ys == [0.01, 0.1]
    np.testing.assert_array_equal(grids["nftsmc+fto"], [[1, 1, 0], [1, 0, 0]])
    summary = map_summary(rows, loss, lag)
    assert summary["pairs"]["nftsmc+fto"] == {"0.01": 0.5, "0.1": 0.0}
    text = map_text(summary)
    assert "at 10 ms: up to 50 %" in text and "at 100 ms: up to 0 %" in text


def test_a_categorical_axis_splits_the_maps_into_panels():
    """One map per controller and allocation: the fault-aware cells survive where the
    fault-blind ones are lost, and the summary and text keep them apart."""
    loss, lag = "fault.loss_fraction", "scenario.rotor_dynamics.time_constant_up_s"
    rows = [
        {
            "status": "ok",
            "allocation": allocation,
            loss: x,
            lag: tau,
            "nftsmc+fto.survived": x <= (0.9 if allocation == "fault-aware" else 0.5),
        }
        for allocation in ("pinv", "fault-aware")
        for tau in (0.01, 0.1)
        for x in (0.0, 0.5, 0.8, 1.0)
    ]
    xs, ys, grids = survival_grids(rows, loss, lag, ("allocation",))
    assert list(grids) == ["nftsmc+fto, allocation fault-aware", "nftsmc+fto, allocation pinv"]
    np.testing.assert_array_equal(grids["nftsmc+fto, allocation pinv"], [[1, 1, 0, 0]] * 2)
    np.testing.assert_array_equal(grids["nftsmc+fto, allocation fault-aware"], [[1, 1, 1, 0]] * 2)
    summary = map_summary(rows, loss, lag, ("allocation",))
    assert summary["panels"] == ["allocation"]
    assert summary["pairs"]["nftsmc+fto, allocation pinv"] == {"0.01": 0.5, "0.1": 0.5}
    text = map_text(summary)
    assert "NFTSMC + FTO, allocation fault-aware, the largest single-rotor loss" in text
    assert "at 100 ms: up to 80 %" in text and "at 100 ms: up to 50 %" in text
