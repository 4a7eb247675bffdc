"""Conveniences for interactive use: one-line reprs of a robot, a spec and a result, a quick
plot of a result and its data frame."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import aero_pin
from aero_pin.exceptions import UnknownNameError


@pytest.fixture(scope="module")
def short_run():
    scenario = dataclasses.replace(aero_pin.load_scenario("paper-exp1"), duration_s=0.5)
    return aero_pin.run(aero_pin.run_spec(scenario, "rigid-lumped", "nftsmc", "fto", seeds=[0, 1]))


def test_a_robot_prints_as_one_line_with_its_numbers(robot):
    text = repr(robot)
    assert "\n" not in text and len(text) < 200
    assert text == (
        "AerialRobot('aero_pin_hexarotor', source='default', 6 rotors, 2 arm joints, "
        "mass 4.17 kg (arm 0.32 kg))"
    )
    assert str(aero_pin.load_borinot()).startswith(
        "AerialRobot('borinot_flynig_arm_2', source='borinot'"
    )


def test_a_spec_and_a_result_print_as_one_line(short_run):
    result = short_run.result
    assert repr(result.spec) == (
        "RunSpec(paper-exp1, rigid-lumped plant, nftsmc + fto, robot aero_pin_hexarotor; "
        "0.5 s at 1000 Hz, seeds [0, 1])"
    )
    assert repr(result) == (
        f"SimResult({result.spec.title}; {len(result.t_s)} samples to 0.5 s, 2 batch members; "
        "complete)"
    )
    stopped = dataclasses.replace(result, complete=False, status="diverged: it fell by t = 0.4 s")
    assert repr(stopped).endswith("; incomplete: diverged: it fell by t = 0.4 s)")


def test_plot_draws_each_channel_against_time_with_its_set_point(short_run):
    result = short_run.result
    figure = result.plot(("x", "theta"), member=1)
    try:
        top, bottom = figure.axes
        t, x = top.lines[0].get_data()
        np.testing.assert_array_equal(t, result.t_s)
        np.testing.assert_array_equal(x, result.x[:, 1, 0])
        assert top.lines[1].get_ydata()[0] == result.target[1, 0]  # the set-point
        np.testing.assert_array_equal(bottom.lines[0].get_ydata(), result.x[:, 1, 4])
        assert bottom.get_ylabel() == "theta [rad]"
        assert figure._suptitle.get_text() == result.spec.title
    finally:
        import matplotlib.pyplot as plt

        plt.close(figure)
    with pytest.raises(UnknownNameError, match="'pitch'.*valid channels are x, y, z, phi"):
        result.plot(("pitch",))


def test_to_dataframe_holds_every_signal_by_time(short_run):
    result = short_run.result
    try:
        import pandas  # noqa: F401
    except ModuleNotFoundError:
        with pytest.raises(ModuleNotFoundError, match="needs pandas.*pip install pandas"):
            result.to_dataframe()
        return
    frame = result.to_dataframe(member=1)
    assert frame.index.name == "t_s" and len(frame) == len(result.t_s)
    np.testing.assert_array_equal(frame["gamma_hat_theta"], result.gamma_hat[:, 1, 4])
    thrust = result.extra["rotor_thrust_n"][:, 1]
    np.testing.assert_array_equal(frame["rotor_thrust_n_5"], thrust[:, 5])
