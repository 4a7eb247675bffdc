"""The vehicle plant's sensing: the delay exact to the sample, the hold between sensor
samples, the noise's mean and variance, the bias walk's variance growing linearly in time,
reproducibility, and the refusals."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from aero_pin.exceptions import ConfigError, ScenarioError
from aero_pin.observers import FiniteTimeObserver
from aero_pin.plants.factory import make_plant
from aero_pin.scenarios import load_scenario
from aero_pin.scenarios.document import scenario_toml
from aero_pin.scenarios.loader import parse_scenario
from aero_pin.sim.loop import LoopTiming, run_closed_loop
from aero_pin.sim.runner import make_law, run_scenario
from aero_pin.vehicle.sensing import Sensing, SensorNoise


def _truth(result, member=0):
    return np.concatenate([result.x[:, member], result.v[:, member]], axis=1)


@pytest.fixture(scope="module")
def short():
    return dataclasses.replace(load_scenario("paper-exp1"), duration_s=0.6)


@pytest.mark.parametrize("delay_s", [0.001, 0.01, 0.037])
def test_a_change_of_the_true_state_reaches_the_controller_delay_s_later(robot, short, delay_s):
    result = run_scenario(
        dataclasses.replace(short, sensing=Sensing(delay_s=delay_s)), plant="vehicle", robot=robot
    ).result
    d = round(delay_s / short.dt_s)
    seen, truth = result.extra["measured_channels"][:, 0], _truth(result)
    assert np.array_equal(seen[d:], truth[:-d])
    assert np.array_equal(seen[:d], np.tile(truth[0], (d, 1)))  # before t = 0: the start
    assert not np.array_equal(seen, truth)  # the state did move


def test_a_slower_sensor_holds_its_sample(robot, short):
    sensing = Sensing(delay_s=0.002, sample_rate_hz=250.0)  # every 4th control sample
    result = run_scenario(dataclasses.replace(short, sensing=sensing), plant="vehicle", robot=robot)
    seen, truth = result.result.extra["measured_channels"][:, 0], _truth(result.result)
    for k in range(8, seen.shape[0]):
        sample = (k // 4) * 4
        assert np.array_equal(seen[k], truth[sample - 2]), k


def test_the_white_noise_has_the_stated_deviation_and_no_mean():
    sensing = Sensing(
        position_noise_m=0.002, attitude_noise_rad=0.003, velocity_noise_m_s=0.02,
        rate_noise_rad_s=0.05,
    )  # fmt: skip
    seeds = list(range(8))
    rows = np.concatenate([SensorNoise(sensing, seeds, 1e-3).chunk(500 * c) for c in range(5)])
    flat = rows.reshape(-1, 12)  # 20000 draws per channel
    n = flat.shape[0]
    sigma = np.repeat([0.002, 0.003, 0.02, 0.05], 3)
    assert np.all(np.abs(flat.mean(axis=0)) < 4.0 * sigma / math.sqrt(n))
    # the sample variance of n Gaussian draws has relative spread sqrt(2 / n) = 1 %
    np.testing.assert_allclose(flat.std(axis=0) / sigma, 1.0, atol=5.0 * math.sqrt(2.0 / n))


def test_the_gyro_bias_walks_with_variance_growing_linearly_in_time():
    walk = 0.01  # rad/s/sqrt(s)
    seeds = list(range(400))
    table = SensorNoise(Sensing(gyro_bias_walk_rad_s_sqrt_s=walk), seeds, 1e-3)
    bias = np.concatenate([table.chunk(500 * c) for c in range(4)])[:, :, 9:]  # 2 s
    assert np.all(bias[0] == 0.0)  # it starts at zero
    for k in (250, 1000, 1999):
        variance = bias[k].var()  # over 400 members x 3 axes
        expected = walk**2 * k * 1e-3
        assert variance == pytest.approx(expected, rel=5.0 * math.sqrt(2.0 / 1200))
    # random access gives the same numbers as walking the chunks in order
    again = SensorNoise(Sensing(gyro_bias_walk_rad_s_sqrt_s=walk), seeds, 1e-3).chunk(1500)
    assert np.array_equal(again[:, :, 9:], bias[1500:])


def test_noise_is_seeded_per_member(robot, short):
    noisy = dataclasses.replace(short, sensing=Sensing(position_noise_m=0.001))
    batch = run_scenario(noisy, plant="vehicle", seeds=[3, 4], robot=robot).result
    alone = run_scenario(noisy, plant="vehicle", seeds=[4], robot=robot).result
    assert np.array_equal(batch.x[:, 1], alone.x[:, 0])
    assert np.array_equal(
        batch.extra["measured_channels"][:, 1], alone.extra["measured_channels"][:, 0]
    )
    assert not np.array_equal(batch.x[:, 0], batch.x[:, 1])
    seen, truth = batch.extra["measured_channels"][:, 0], _truth(batch)
    assert 0.0005 < np.std(seen[:, :3] - truth[:, :3]) < 0.002


def test_bad_sensing_is_refused_at_spec_time():
    base = scenario_toml(dataclasses.replace(load_scenario("paper-exp1"), duration_s=1.0))
    for table, message in (
        ("delay_s = -0.01", "delay_s = -0.01 is not allowed"),
        ("delay_s = 0.0105", "not a whole number of control periods"),
        ("delay_s = 2.0", "not shorter than the run"),
        ("sample_rate_hz = 300.0", "does not divide the control rate"),
        ("lag_s = 0.1", "unknown key"),
    ):
        with pytest.raises(ScenarioError, match=message):
            parse_scenario(tomllib.loads(base + f"\n[sensing]\n{table}\n"), "bad.toml")
    ok = parse_scenario(tomllib.loads(base + "\n[sensing]\ndelay_s = 0.01\n"), "ok.toml")
    assert parse_scenario(tomllib.loads(scenario_toml(ok)), "again.toml") == ok


def test_a_part_of_your_own_on_a_sensing_vehicle_is_refused_clearly(robot, short):
    plant = make_plant(
        "vehicle", dataclasses.replace(short, sensing=Sensing(delay_s=0.01)), [0], robot=robot
    )

    class Halved(FiniteTimeObserver):
        def step(self, state, x2, u_prev, f, g, timing):
            state, gamma_hat = super().step(state, x2, u_prev, f, g, timing)
            return state, 0.5 * gamma_hat

    from aero_pin.control import NFTSMC

    law = make_law(plant, NFTSMC(), short.timing)
    x0, v0 = short.initial_state(1)
    with pytest.raises(ConfigError, match=r"\[sensing\] runs in the compiled closed loop only"):
        run_closed_loop(plant, law, Halved(), x0, v0, short.target(1), LoopTiming(0.6, short.dt_s))
