"""A user's sweep of runs writes a report with a table, a conclusion and figures (a line plot
per metric over one axis, a heat map per metric over two); a lost run is named lost."""

from __future__ import annotations

import numpy as np
from matplotlib import image as mpimg
from matplotlib.axes import Axes

from aero_pin.analysis.lost import holes
from aero_pin.analysis.sweep_runs import (
    plot_heatmaps,
    plot_lines,
    runs_conclusion,
    runs_outputs,
    runs_table,
)

RUN = "nftsmc+fto.multibody"


def _row(point: int, values: dict, error_m: float | None, status: str = "ok") -> dict:
    lost = error_m is None
    return {
        "point": point,
        **values,
        f"{RUN}.complete": not lost,
        f"{RUN}.peak_position_error_m": 9.9 if lost else 2 * error_m,
        f"{RUN}.final_position_error_m": 99.0 if lost else error_m,
        f"{RUN}.peak_attitude_error_rad": 0.01,
        f"{RUN}.rotor_saturated_fraction": 0.0,
        "status": status,
        "reason": "",
    }


def test_one_axis_table_conclusion_and_line_plot(tmp_path):
    rows = [
        _row(0, {"robot.arm.tip_mass_kg": 0.08}, 0.001),
        _row(1, {"robot.arm.tip_mass_kg": 0.16}, 0.004),
        _row(2, {"robot.arm.tip_mass_kg": 0.32}, None),  # lost
    ]
    axes = ["robot.arm.tip_mass_kg"]
    conclusion = runs_conclusion(rows, axes)
    assert (
        "final position error from 1 mm (robot.arm.tip_mass_kg = 0.08) to 4 mm "
        "(robot.arm.tip_mass_kg = 0.16)" in conclusion
    )
    assert "**lost** at 1 of 3 points (robot.arm.tip_mass_kg = 0.32)" in conclusion
    assert "99" not in conclusion and "9.9" not in conclusion  # the lost run's numbers
    table = runs_table(rows, axes)
    lost_row = table.splitlines()[-1]
    assert lost_row.startswith("| 2 | 0.32 | nftsmc+fto on multibody | **lost**")
    assert lost_row.count("**lost**") == 5 and "99" not in lost_row
    name = plot_lines(rows, axes[0], tmp_path, "tip mass")
    assert name == "sweep_lines.png" and (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    headline, figures, body = runs_outputs(rows, axes, tmp_path, "tip mass", grid=True)
    assert headline == conclusion and figures == ["sweep_lines.png"] and table in body
    assert holes(headline + body) == []


def test_two_axes_draw_a_heat_map_with_the_values_where_they_belong(tmp_path, monkeypatch):
    rows = [
        _row(k, {"a": a, "b": b}, 0.001 * (1 + a + 10 * b))
        for k, (a, b) in enumerate((a, b) for a in (0.0, 1.0, 2.0) for b in (0, 1))
    ]
    drawn = []
    original = Axes.imshow

    def spy(self, image, *args, **kwargs):
        drawn.append(np.array(image))
        return original(self, image, *args, **kwargs)

    monkeypatch.setattr(Axes, "imshow", spy)
    name = plot_heatmaps(rows, ["a", "b"], tmp_path, "two axes")
    peak = drawn[0]  # peak position error [mm]: rows over a, columns over b
    expected = np.array([[2 * (1 + a + 10 * b) for b in (0, 1)] for a in (0.0, 1.0, 2.0)])
    np.testing.assert_allclose(peak, expected)
    assert mpimg.imread(tmp_path / name).shape[2] == 4
    _, figures, body = runs_outputs(rows, ["a", "b"], tmp_path, "two", grid=False)
    assert figures == [] and "sampled at random has no figure" in body
