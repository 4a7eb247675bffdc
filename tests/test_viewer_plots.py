"""The replay page's time-series panels: the numbers they draw are the result's, a ghost is
resampled onto the run's clock, and the page carries them with no address to fetch."""

from __future__ import annotations

import json
import re

import numpy as np
from test_viewer import fault_flight, synthetic_result

from aero_pin.viewer.plots import MAX_POINTS, panels, panels_json, plots_html
from aero_pin.viewer.trajectory import trajectory_from_result


def _by_title(drawn):
    return {p.title: p for p in drawn}


def test_the_panels_draw_the_results_own_numbers(robot):
    result = fault_flight(2.0)
    traj = trajectory_from_result(result, robot)
    drawn = _by_title(panels(result, traj))
    assert list(drawn) == [
        "position error (target - position)",
        "attitude",
        "rotor thrusts",
        "arm angles",
        "observer: pitch estimate vs truth",
    ]
    error = drawn["position error (target - position)"].series
    np.testing.assert_array_equal(error[0].values, 0.6 - result.x[:, 0, 0])  # e_x = x_d - x
    np.testing.assert_array_equal(error[2].values, 0.3 - result.x[:, 0, 2])
    thrust = drawn["rotor thrusts"].series
    assert [s.label for s in thrust] == [f"rotor {k}" for k in range(1, 7)]
    np.testing.assert_array_equal(thrust[1].values, result.extra["rotor_thrust_n"][:, 0, 1])
    arm = drawn["arm angles"].series
    np.testing.assert_array_equal(arm[1].values, result.extra["q_arm_rad"][:, 0, 1])
    truth = drawn["observer: pitch estimate vs truth"].series[1]
    assert truth.label == "true gamma" and truth.dash  # the reference dotted


def test_a_ghost_is_resampled_onto_the_runs_clock_and_stops_where_it_stopped(robot):
    result = fault_flight(2.0)
    t = np.arange(101) / 100.0  # the ghost's log: 1 s at 100 Hz, x = 0.5 t
    x = np.zeros((t.size, 6))
    x[:, 0] = 0.5 * t
    ghost = synthetic_result(t[::2], x[::2], target=(0.6, 0.0, 0.3), plant="rigid-lumped")
    drawn = _by_title(panels(result, trajectory_from_result(result, robot), ghost=ghost))
    ghost_x = drawn["position error (target - position)"].series[3]
    assert ghost_x.label == "e_x (rigid-lumped, ghost)" and ghost_x.dash
    before = result.t_s <= 1.0  # the ghost logged every 20 ms up to 1 s
    np.testing.assert_allclose(ghost_x.values[before], 0.6 - 0.5 * result.t_s[before], atol=1e-12)
    assert np.isnan(ghost_x.values[result.t_s > 1.0]).all()  # nothing drawn after its end
    data = json.loads(panels_json(result.t_s, 0.0, list(drawn.values())))
    values = data["panels"][0]["series"][3]["values"]
    assert values[-1] is None and values[0] == 0.6


def test_a_long_run_is_drawn_from_at_most_max_points_samples(robot):
    n = 3 * MAX_POINTS + 7
    t = np.arange(n) / 1000.0
    x = np.zeros((n, 6))
    x[:, 2] = np.sin(t)
    result = synthetic_result(t, x, plant="paper")
    data = json.loads(panels_json(t, 0.0, panels(result, trajectory_from_result(result, robot))))
    assert len(data["t"]) <= MAX_POINTS + 1 and data["t"][-1] == round(t[-1], 5)
    assert data["t"][:3] == [0.0, 0.004, 0.008]  # every 4th sample
    e_z = data["panels"][0]["series"][2]["values"]
    assert e_z[1] == float(f"{-np.sin(0.004):.5g}")


def test_the_panels_html_is_inline_and_names_no_address(robot):
    result = fault_flight(0.5)
    text = plots_html(result, trajectory_from_result(result, robot))
    assert "var uPlot=" in text and "MIT License" in text and "aeroPinPlots" in text
    assert "<script src" not in text and not re.findall(r"https?://", text)
    data = re.search(r'type="application/json">(.*?)</script>', text, re.S).group(1)
    assert len(json.loads(data)["panels"]) == 5
