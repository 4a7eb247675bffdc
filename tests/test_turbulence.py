"""Dryden turbulence (MIL-F-8785C, low altitude): the intensities and scale lengths against the
spec's formulas, the stationary variances against sigma^2 (exactly, from the Lyapunov
covariance, and as sample variances over seeds), the Welch power spectrum of long seeded
series against the spec's transfer functions, the series the same for the same seed however
it is asked for (and different for another), a batch member's wind that of its own run, and
the refusals."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_lyapunov
from scipy.signal import welch

from aero_pin.exceptions import ScenarioError
from aero_pin.plants.time_table import StageTable
from aero_pin.scenarios import load_scenario
from aero_pin.scenarios.document import scenario_toml
from aero_pin.scenarios.loader import parse_scenario
from aero_pin.sim.runner import run_scenario
from aero_pin.vehicle.air import Aero, Wind
from aero_pin.vehicle.dryden import (
    DrydenSeries,
    dryden_intensities,
    exact_steps,
    one_sided_psd,
    shaping_filters,
)

W20, ALTITUDE, AIRSPEED, STEP = 10.0, 5.0, 10.0, 0.005
"""The test field: W20 [m/s], h [m], V [m/s] (time scales T_u = 3.66 s, T_w = 0.5 s) and the
grid step [s] (a 100 Hz control rate's half period)."""
SEEDS = (0, 1, 2)


def test_the_intensities_and_lengths_are_the_spec_formulas_in_feet():
    sigma, length = dryden_intensities(W20, ALTITUDE)
    h_ft = ALTITUDE / 0.3048
    assert sigma[2] == pytest.approx(1.0, rel=1e-15)  # 0.1 W20
    assert sigma[0] == sigma[1] == pytest.approx(1.0 / (0.177 + 0.000823 * h_ft) ** 0.4)
    assert length[2] == ALTITUDE  # L_w = h
    assert length[0] == pytest.approx(h_ft / (0.177 + 0.000823 * h_ft) ** 1.2 * 0.3048)
    top_sigma, top_length = dryden_intensities(W20, 304.8)  # at 1000 ft the three agree
    np.testing.assert_allclose(top_sigma, 1.0, rtol=1e-12)
    np.testing.assert_allclose(top_length, 304.8, rtol=1e-12)


def test_the_filters_variances_are_sigma_squared():
    sigma, length = dryden_intensities(W20, ALTITUDE)
    A, B, C = shaping_filters(sigma, length, AIRSPEED)
    covariance = C @ solve_continuous_lyapunov(A, -B @ B.T) @ C.T
    np.testing.assert_allclose(np.diag(covariance), sigma**2, rtol=1e-10)
    np.testing.assert_allclose(covariance - np.diag(np.diag(covariance)), 0.0, atol=1e-12)
    for component in range(3):  # the spec's spectra integrate to sigma^2 too
        omega = np.geomspace(1e-6, 1e6, 400_001)
        psd = one_sided_psd(sigma[component], length[component], AIRSPEED, component, omega)
        assert np.trapezoid(psd, omega) == pytest.approx(sigma[component] ** 2, rel=1e-3)


@pytest.mark.parametrize(
    ("altitude_m", "airspeed_m_s", "step_s"),
    [(5.0, 10.0, 0.0005), (5.0, 10.0, 0.005), (300.0, 0.5, 0.0005), (2.0, 40.0, 0.05)],
)
def test_the_closed_form_steps_are_van_loans_exponential(altitude_m, airspeed_m_s, step_s):
    # the second algorithm: exp([[-A, B B^T], [0, A^T]] h) gives Ad and Qd (Van Loan 1978)
    sigma, length = dryden_intensities(W20, altitude_m)
    A, B, _ = shaping_filters(sigma, length, airspeed_m_s)
    n = A.shape[0]
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n], block[:n, n:], block[n:, n:] = -A, B @ B.T, A.T
    E = expm(block * step_s)
    Ad, Qd = E[n:, n:].T, E[n:, n:].T @ E[:n, n:]
    ad, root_q, root_p, _ = exact_steps(sigma, length, airspeed_m_s, step_s)
    np.testing.assert_allclose(ad, Ad, rtol=1e-10, atol=1e-14)
    scale = np.sqrt(np.outer(np.diag(Qd), np.diag(Qd)))  # each entry against its own size
    np.testing.assert_allclose((root_q @ root_q.T) / scale, Qd / scale, rtol=0, atol=1e-8)
    stationary = solve_continuous_lyapunov(A, -B @ B.T)
    scale = np.sqrt(np.outer(np.diag(stationary), np.diag(stationary)))
    np.testing.assert_allclose((root_p @ root_p.T) / scale, stationary / scale, atol=1e-9)


@pytest.fixture(scope="module")
def long_series():
    """2^20 grid steps (5243 s) of three seeds, u v w along world x y z: (T, 3, 3)."""
    sigma, length = dryden_intensities(W20, ALTITUDE)
    series = DrydenSeries(sigma, length, AIRSPEED, np.eye(3), SEEDS, 0, STEP)
    return sigma, length, series.at_nodes(np.arange(2**20))


def test_the_sample_variances_are_sigma_squared(long_series):
    sigma, _, values = long_series
    ratio = values.var(axis=0) / sigma**2  # (seeds, components)
    # about 700 independent samples of u per seed: a standard error near 5 %
    assert np.all(np.abs(ratio - 1.0) < 0.15), ratio
    assert np.all(np.abs(ratio.mean(axis=0) - 1.0) < 0.08), ratio
    assert np.abs(values.mean(axis=0)).max() < 0.3 * sigma.max()


def test_the_welch_spectrum_is_the_spec_transfer_functions(long_series):
    sigma, length, values = long_series
    f, psd = welch(values, fs=1.0 / STEP, nperseg=2**14, axis=0)  # one-sided, per Hz
    # 0.1 .. 5 Hz: 8+ bins per band, far below the 100 Hz Nyquist (aliasing < 0.1 %)
    edges = np.geomspace(0.1, 5.0, 7)
    for component in range(3):
        theory = (
            2
            * math.pi
            * one_sided_psd(
                sigma[component], length[component], AIRSPEED, component, 2 * math.pi * f
            )
        )
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            band = (f >= lo) & (f < hi)
            ratio = (psd[band, :, component] / theory[band, None]).mean(axis=0)  # per seed
            assert np.all(np.abs(ratio - 1.0) < 0.2), (component, lo, ratio)
            assert abs(ratio.mean() - 1.0) < 0.1, (component, lo, ratio)
    # the spectrum falls by the spec's factor from 0.1 Hz to 5 Hz (not flat, not misplaced)
    for component in range(3):
        drop = one_sided_psd(1.0, length[component], AIRSPEED, component, 2 * math.pi * 5.0)
        assert (
            drop / one_sided_psd(1.0, length[component], AIRSPEED, component, 2 * math.pi * 0.1)
            < 0.05
        )


def test_the_same_seed_gives_the_same_field_however_it_is_asked_for():
    wind = Wind(mean_m_s=(3.0, 4.0, 0.0), turbulence_w20_m_s=8.0, turbulence_altitude_m=20.0,
                turbulence_seed=3)  # fmt: skip
    dt, steps = 0.001, 2400
    whole = StageTable(wind.stage_velocity([7, 8], dt), dt, steps).block(0, steps + 1)
    pieces = StageTable(wind.stage_velocity([7, 8], dt), dt, steps, chunk_steps=37)
    again = np.concatenate([pieces.chunk(k) for k in range(0, steps + 1, 37)])
    assert np.array_equal(whole, again)
    one_by_one = StageTable(wind.stage_velocity([7, 8], dt), dt, steps)
    for k in (2399, 0, 1234, 501, 500, 499):  # any order, across block edges
        assert np.array_equal(one_by_one.stages(k), whole[k])
    alone = StageTable(wind.stage_velocity([8], dt), dt, steps).block(0, steps + 1)
    assert np.array_equal(alone[:, :, 0], whole[:, :, 1])  # member 8's field is its own
    assert not np.array_equal(whole[:, :, 0], whole[:, :, 1])
    other = dataclasses.replace(wind, turbulence_seed=4)
    assert not np.array_equal(
        StageTable(other.stage_velocity([7, 8], dt), dt, steps).block(0, 10), whole[:10]
    )
    # the end stage of step k is the node at t_{k+1}, the start of step k + 1 (continuous)
    assert np.array_equal(whole[:-1, 2], whole[1:, 0])
    # u along the mean wind (0.6, 0.8), v to its left, w up: the mean is (3, 4, 0)
    turbulence = whole - np.array([3.0, 4.0, 0.0])
    along = turbulence[..., :2] @ np.array([0.6, 0.8])
    sigma, _ = dryden_intensities(8.0, 20.0)
    assert along.std() > 0.3 * sigma[0]


def test_a_batch_members_turbulent_run_is_its_own_run(robot):
    scenario = dataclasses.replace(
        load_scenario("paper-exp1"),
        duration_s=0.6,
        wind=Wind(mean_m_s=(2.0, 0.0, 0.0), turbulence_w20_m_s=15.0, turbulence_altitude_m=5.0),
        aero=Aero(body_drag_coeff_n_s2_m2=(0.3, 0.3, 0.5)),
    )
    batch = run_scenario(scenario, plant="vehicle", seeds=[0, 1], robot=robot).result
    alone = run_scenario(scenario, plant="vehicle", seeds=[1], robot=robot).result
    assert np.array_equal(batch.x[:, 1], alone.x[:, 0])
    assert not np.array_equal(batch.x[:, 0], batch.x[:, 1])  # the members' fields differ
    still = dataclasses.replace(scenario, wind=Wind(mean_m_s=(2.0, 0.0, 0.0)))
    calm = run_scenario(still, plant="vehicle", seeds=[1], robot=robot).result
    assert np.abs(alone.x[-1, 0, :3] - calm.x[-1, 0, :3]).max() > 1e-6  # it pushes


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("turbulence_w20_m_s = -1.0", "turbulence_w20_m_s = -1.0 is not allowed: it must be >= 0"),
        ("turbulence_w20_m_s = 5.0", "needs turbulence_altitude_m"),
        ("turbulence_w20_m_s = 5.0\nturbulence_altitude_m = 400.0", "holds up to 304.8 m"),
        ("turbulence_w20_m_s = 5.0\nturbulence_altitude_m = 0.0", "turbulence_altitude_m = 0.0"),
        ("turbulence_w20_m_s = 5.0\nturbulence_altitude_m = 10.0", "needs an advection speed"),
        ("turbulence_airspeed_m_s = -2.0", "turbulence_airspeed_m_s = -2.0 is not allowed"),
        ("turbulence_seed = 1.5", "turbulence_seed = 1.5 is not allowed"),
        ("turbulence_seed = -1", "turbulence_seed = -1 is not allowed"),
        ("turbulence = 5.0", "unknown key"),
    ],
)
def test_bad_turbulence_is_refused(table, message):
    base = scenario_toml(dataclasses.replace(load_scenario("paper-exp1"), duration_s=2.0))
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(tomllib.loads(base + "\n[wind]\n" + table + "\n"), "bad.toml")


def test_turbulence_round_trips_through_the_scenario_document():
    base = scenario_toml(dataclasses.replace(load_scenario("paper-exp1"), duration_s=2.0))
    text = base + (
        "\n[wind]\nturbulence_w20_m_s = 6.0\nturbulence_altitude_m = 10.0\n"
        "turbulence_airspeed_m_s = 4.0\nturbulence_seed = 9\n"
    )
    ok = parse_scenario(tomllib.loads(text), "ok.toml")
    assert ok.wind.turbulence_seed == 9 and ok.wind.airspeed_m_s == 4.0
    again = parse_scenario(tomllib.loads(scenario_toml(ok)), "again.toml")
    assert again == ok and isinstance(again.wind.turbulence_seed, int)
