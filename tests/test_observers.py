"""Disturbance observers on an open-loop channel model xdd = f(x2) + g u + gamma(t).

The plant is integrated with RK4 at the control step (f is linear in x2, u is held, gamma
is smooth, so RK4's error, ~1e-15, is far below any tolerance here). f = F0 - C x2 has
gravity on z and a damping term, so the drift changes with the state.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from aero_pin.exceptions import ConfigError, DimensionError, InvalidGain, UnknownNameError
from aero_pin.observers import (
    DEFAULT_LIPSCHITZ,
    FTOGains,
    LinearDOB,
    error_convergence_time_s,
    make_observer,
    observer_names,
    printed_eq20_bound_s,
    settling_bound_s,
)
from aero_pin.params import VehicleParams
from aero_pin.timing import Timing

TAU = 1e-3
TIMING = Timing(1.0, TAU)
"""The observers' period as the run's Timing (its duration is not read)."""
VEHICLE = VehicleParams()
M_T = VEHICLE.total_mass_kg
G = np.array([1 / M_T] * 3 + [1 / i for i in VEHICLE.inertia_kg_m2])
F0 = np.array([0.0, 0.0, -VEHICLE.gravity_m_s2, 0.0, 0.0, 0.0])
DAMPING = np.array([0.3, 0.2, 0.1, 0.5, 0.4, 0.6])
HOVER_U = np.array([0.0, 0.0, VEHICLE.gravity_m_s2 * M_T, 0.0, 0.0, 0.0])

MU1_ORDER2 = 3.65
"""Attractor of the order-2 differentiator's z_1 error in units of L tau^2 (measured by
tests/test_differentiator.py's normalised map). The observers' floor is mu_1 L tau^2."""
FLOOR = MU1_ORDER2 * DEFAULT_LIPSCHITZ * TAU**2  # 1.8e-4 at L = 50, 1 kHz

CONSTANT = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.2])
AMP = np.array([0.4, 0.3, -0.5, 0.2, 0.25, -0.15])
OMEGA = np.array([1.0, 2.0, 1.5, 3.0, 2.5, 0.8])
PHASE = np.array([0.3, 1.0, 0.0, 2.0, 0.5, 1.2])


def drift(x2):
    return F0 - DAMPING * x2


def smooth_input(t, n):
    """A known, non-trivial held input: hover thrust on z plus sinusoids, per member."""
    amp = np.array([0.8, -0.6, 1.5, 0.05, -0.04, 0.03])
    omega = np.array([1.3, 2.1, 0.7, 1.7, 2.9, 1.1])
    offset = 0.1 * np.arange(n)[:, None]
    return HOVER_U + amp * np.sin(omega * t + offset)


def chattering_input(t, n):
    """The smooth input plus a sign flip at every sample on x and pitch (like a sign() law)."""
    u = smooth_input(t, n)
    flip = (-1.0) ** round(t / TAU)
    u[:, 0] += 0.5 * flip
    u[:, 4] += 0.02 * flip
    return u


def constant_gamma(t, n):
    return np.broadcast_to(CONSTANT, (n, 6))


def sine_gamma(t, n):
    return np.broadcast_to(AMP * np.sin(OMEGA * t + PHASE), (n, 6))


def zero_gamma(t, n):
    return np.zeros((n, 6))


def simulate(observer, gamma, duration_s, n=1, x2_0=None, u_fn=smooth_input, state_edit=None):
    """Run plant + observer; return times, estimates (K+1, n, 6), truth, the states."""
    steps = int(round(duration_s / TAU))
    x2 = np.zeros((n, 6)) if x2_0 is None else np.array(x2_0, dtype=float)
    state = observer.init_state(x2, drift(x2), G)
    if state_edit is not None:
        state = state_edit(state)
    t = np.arange(steps + 1) * TAU
    est = np.empty((steps + 1, n, 6))
    est[0] = observer.initial_estimate(state)
    states = [state]

    def rhs(s, v, u):
        return drift(v) + G * u + gamma(s, n)

    for k in range(1, steps + 1):
        s0 = t[k - 1]
        u = u_fn(s0, n)
        k1 = rhs(s0, x2, u)
        k2 = rhs(s0 + TAU / 2, x2 + TAU / 2 * k1, u)
        k3 = rhs(s0 + TAU / 2, x2 + TAU / 2 * k2, u)
        k4 = rhs(s0 + TAU, x2 + TAU * k3, u)
        x2 = x2 + TAU / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        state, est[k] = observer.step(state, x2, u, drift(x2), G, TIMING)
        states.append(state)
    truth = np.array([gamma(s, n) for s in t])
    return t, est, truth, states


# --- recovery of known disturbances ------------------------------------------------------

SETTLE_S = 0.5
"""Settling time allowed from a start at gamma_hat = 0 with gamma(0) up to 0.5: the
order-2 differentiator at L = 50 recovers from a unit jump to 0.05 in ~0.34 s."""


@pytest.mark.parametrize(
    ("name", "options", "tolerance"),
    [
        ("fto", {}, 1.5 * FLOOR),
        ("reduced", {}, 1.5 * FLOOR),
        ("reduced", {"form": "direct"}, 2.5 * FLOOR),
    ],
)
@pytest.mark.parametrize("gamma", [constant_gamma, sine_gamma])
def test_observer_recovers_constant_and_sinusoidal_disturbances(name, options, tolerance, gamma):
    """After 0.5 s, |gamma_hat - gamma| stays within 1.5 mu_1 L tau^2 (2.7e-4) on all six
    channels: the differentiator's discretisation floor. The direct form also carries the
    input steps of the sinusoidal input, hence its wider band."""
    t, est, truth, _ = simulate(make_observer(name, **options), gamma, 2.0)
    err = np.abs(est - truth)[t >= SETTLE_S]
    assert err.max() <= tolerance, err.max(axis=(0, 1))


def test_the_direct_form_suffers_from_a_chattering_input_the_others_do_not():
    """X2's rate jumps with every input step; only the direct form differentiates them."""
    errors = {}
    for label, name, options in [
        ("fto", "fto", {}),
        ("collapsed", "reduced", {}),
        ("direct", "reduced", {"form": "direct"}),
    ]:
        observer = make_observer(name, **options)
        t, est, truth, _ = simulate(observer, sine_gamma, 1.5, u_fn=chattering_input)
        errors[label] = np.abs(est - truth)[t >= SETTLE_S, 0]  # (K, 6)
    assert errors["fto"].max() <= 1.5 * FLOOR
    assert errors["collapsed"].max() <= 1.5 * FLOOR
    # x and pitch carry the chattering: 100x worse there, unaffected elsewhere.
    assert errors["direct"][:, [0, 4]].max(axis=0).min() > 100 * FLOOR
    assert errors["direct"][:, [1, 2, 3, 5]].max() <= 2.5 * FLOOR


def test_observer_layer_gains_have_no_effect_the_differentiator_has_all_of_it():
    """docs/design.md 3.7: changing l2, l3, l4, lambda1, lambda2 by large factors moves gamma_hat
    by < 1e-6 after the start (~1000x below the floor); doubling L moves it by > 1e-4."""
    base = make_observer("fto")
    other_gains = make_observer("fto", l2=50.0, l3=0.1, l4=7.0, lambda1=1.0, lambda2=9.0)
    other_lip = make_observer("fto", lipschitz=2 * DEFAULT_LIPSCHITZ)
    runs = [simulate(obs, sine_gamma, 1.5)[:2] for obs in (base, other_gains, other_lip)]
    t = runs[0][0]
    late = t >= SETTLE_S
    assert np.abs(runs[1][1] - runs[0][1])[late].max() < 1e-6
    assert np.abs(runs[2][1] - runs[0][1])[late].max() > 1e-4


def test_printed_eq22_leaves_a_bias_that_grows_with_the_integral_of_gu():
    """Printed (22) minus corrected (22) is l1 (X2 - X2_hat) = l1 X_e, with X2_hat the
    closed-form solution of (14) under the held input; on z (hover) it grows like
    about -l1 int(G U) = -0.196 t [m/s^2] (less the velocity gamma builds up), while the
    corrected error stays at the floor."""
    gains = FTOGains()
    printed = make_observer("fto", printed_eq22=True)
    corrected = make_observer("fto")
    t, est_p, truth, _ = simulate(printed, constant_gamma, 3.0)
    t, est_c, _, states = simulate(corrected, constant_gamma, 3.0)
    x2 = np.array([s.x2_hat + s.xe for s in states])  # measured velocity
    # closed form of (14) from X2_hat(0) = X2(0) = 0 under the held input:
    # X2_hat(t_k) = e^{-l1 t_k} sum_{j<k} e^{l1 t_{j+1}} (1 - e^{-l1 tau}) / l1 G u_j
    u = np.array([smooth_input(s, 1) for s in t[:-1]])
    per_step = -math.expm1(-gains.l1 * TAU) / gains.l1 * G * u
    grown = np.cumsum(np.exp(gains.l1 * t[1:])[:, None, None] * per_step, axis=0)
    x2_hat = np.concatenate([np.zeros((1, 1, 6)), np.exp(-gains.l1 * t[1:])[:, None, None] * grown])
    predicted_bias = gains.l1 * (x2 - x2_hat)
    late = t >= SETTLE_S
    np.testing.assert_allclose((est_p - truth)[late], predicted_bias[late], atol=1.5 * FLOOR)
    assert np.abs(est_c - truth)[late].max() <= 1.5 * FLOOR
    bias_z = np.abs(est_p - truth)[:, 0, 2]
    one, three = (int(round(t_s / TAU)) for t_s in (1.0, 3.0))
    assert bias_z[three] > 2.5 * bias_z[one] > 2.5 * 0.15
    assert bias_z[three] > 1000 * FLOOR


# --- the error system (17) and the finite-time bound (20) ---------------------------------


def test_bound_formulas_for_the_paper_gains():
    """Corrected T_x is Lemma 1's 1/(rho1 (1-p)) + 1/(rho2 (q-1)); printed (20) is not."""
    gains = FTOGains()
    p = (gains.lambda1 + gains.lambda2) / (2 * gains.lambda2)  # 0.8
    q = (gains.lambda1 + gains.lambda2) / (2 * gains.lambda1)  # 4/3
    rho1, rho2 = 2**p * gains.l3, 2**q * gains.l4
    assert settling_bound_s(gains) == pytest.approx(1 / (rho1 * (1 - p)) + 1 / (rho2 * (q - 1)))
    assert settling_bound_s(gains) == pytest.approx(3.105, abs=1e-3)
    assert printed_eq20_bound_s(gains) == pytest.approx(0.2088, abs=1e-4)


def simulate_error_system(gains, x0, t_end):
    """Integrate (17) for one channel with an event at x = 0 (second algorithm)."""

    def hit_zero(_t, x):
        return x[0] - 1e-12 * np.sign(x0)

    hit_zero.terminal = True
    sol = solve_ivp(
        lambda _t, x: gains.error_rate(x),
        (0.0, t_end),
        [x0],
        events=hit_zero,
        rtol=1e-10,
        atol=1e-14,
        method="LSODA",
    )
    return sol.t_events[0][0]


@pytest.mark.parametrize("x0", [1e-3, 0.5, -2.0, 40.0])
def test_error_system_converges_in_the_quadrature_time(x0):
    gains = FTOGains()
    assert simulate_error_system(gains, x0, 10.0) == pytest.approx(
        error_convergence_time_s(gains, x0), rel=1e-3
    )


def test_error_system_respects_the_corrected_bound_and_breaks_the_printed_one():
    """For every start, T(x0) <= T_x (fixed-time bound); already from x0 = 0.2 it exceeds the
    printed (20). With l2 -> 0 the worst case (1.44 s for the paper's l3, l4, lambdas) is
    within a factor 2.2 of T_x = 3.1 s (Lemma 1 bounds its two phases separately) and 7x
    the printed 0.21 s."""
    gains = FTOGains()
    times = [error_convergence_time_s(gains, x0) for x0 in np.logspace(-6, 8, 29)]
    assert max(times) < settling_bound_s(gains)
    assert error_convergence_time_s(gains, 0.2) > printed_eq20_bound_s(gains)
    weak = FTOGains(l2=1e-9)
    worst = error_convergence_time_s(weak, 1e8)
    assert settling_bound_s(weak) / 2.2 < worst < settling_bound_s(weak)
    assert worst > 6.5 * printed_eq20_bound_s(weak)


def test_observer_error_follows_17_and_eq_21_when_started_away_from_zero():
    """X_e_til(0) = 0.5 in the observer: it reaches 1e-3 in T(0.5) - T(1e-3) (to the Euler
    step and the differentiator floor), inside T_x and after the printed (20); meanwhile
    the estimate's error is -l1 X_e_til, eq. (21)."""
    gains = FTOGains()
    x0 = 0.5

    def offset(state):
        return state._replace(xe_hat=state.xe_hat - x0)

    t, est, truth, states = simulate(
        make_observer("fto"), constant_gamma, 1.5, x2_0=np.zeros((1, 6)), state_edit=offset
    )
    x_til = np.array([s.xe - s.xe_hat for s in states])[:, 0, :]  # (K+1, 6)
    below = np.argmax(np.abs(x_til) < 1e-3, axis=0)
    expected = error_convergence_time_s(gains, x0) - error_convergence_time_s(gains, 1e-3)
    np.testing.assert_allclose(t[below], expected, atol=5e-3)
    assert printed_eq20_bound_s(gains) < expected < settling_bound_s(gains)
    late = t >= SETTLE_S
    np.testing.assert_allclose((est - truth)[late, 0, :], -gains.l1 * x_til[late], atol=1.5 * FLOOR)


# --- start at zero ---------------------------------------------------------------------

ALL_OBSERVERS = [
    ("fto", {}),
    ("fto", {"printed_eq22": True}),
    ("reduced", {}),
    ("reduced", {"form": "direct"}),
    ("dob", {}),
    ("none", {}),
]


@pytest.mark.parametrize(("name", "options"), ALL_OBSERVERS)
def test_estimate_starts_at_exactly_zero_and_gravity_is_not_a_disturbance(name, options):
    """gamma = 0 at hover with f_z = -9.8: the estimate is exactly 0 at t = 0 and stays at
    the floor (not 9.8) over the first 50 ms; the printed (22) drifts by l1 * 9.8 * t."""
    x2_0 = np.array([[0.2, -0.1, 0.3, 0.05, -0.02, 0.01]])
    observer = make_observer(name, **options)
    t, est, _, states = simulate(observer, zero_gamma, 0.05, x2_0=x2_0)
    assert np.array_equal(observer.initial_estimate(states[0]), np.zeros((1, 6)))
    assert np.array_equal(est[0], np.zeros((1, 6)))
    drift_allowance = 0.02 * 9.8 * 0.05 if options.get("printed_eq22") else 0.0
    assert np.abs(est[1:]).max() <= 3 * FLOOR + drift_allowance * 1.01


# --- the linear DOB ----------------------------------------------------------------------


def test_dob_is_a_first_order_lag_step_response():
    """With f constant and a held input, x2 is linear between samples, so the sampled DOB
    equals the continuous lag exactly: gamma_hat = gamma (1 - exp(-L (t - t0)))."""
    dob = LinearDOB(bandwidth_rad_s=12.0)
    step_at = 0.2
    n = 2
    f = np.broadcast_to(F0, (n, 6))
    x2 = np.array([[0.1, 0.0, -0.2, 0.0, 0.05, 0.0], [0.0, 0.3, 0.0, -0.1, 0.0, 0.2]])
    state = dob.init_state(x2, f, G)
    steps = 1000
    est = np.empty((steps + 1, n, 6))
    est[0] = dob.initial_estimate(state)
    for k in range(1, steps + 1):
        t_prev = (k - 1) * TAU
        u = smooth_input(t_prev, n)
        gamma = CONSTANT if t_prev >= step_at - 1e-12 else np.zeros(6)
        x2 = x2 + TAU * (f + G * u + gamma)
        state, est[k] = dob.step(state, x2, u, f, G, TIMING)
    t = np.arange(steps + 1) * TAU
    lag = np.where(t >= step_at, 1.0 - np.exp(-12.0 * (t - step_at)), 0.0)
    expected = np.broadcast_to(lag[:, None, None] * CONSTANT, est.shape)
    np.testing.assert_allclose(est, expected, rtol=0, atol=1e-12)


def test_dob_sinusoid_has_the_lag_gain_and_phase():
    """Steady state of L / (s + L): amplitude L / sqrt(L^2 + w^2), phase -atan(w / L)."""
    lbw = LinearDOB().bandwidth_rad_s
    t, est, _, _ = simulate(LinearDOB(), sine_gamma, 1.5)
    gain = lbw / np.sqrt(lbw**2 + OMEGA**2)
    phase = -np.arctan(OMEGA / lbw)
    late = t >= 1.0  # exp(-10) transient gone
    expected = gain * AMP * np.sin(OMEGA * t[late, None] + PHASE + phase)
    np.testing.assert_allclose(est[late, 0, :], expected, atol=2e-5)


# --- batch, names and errors --------------------------------------------------------------


@pytest.mark.parametrize(("name", "options"), ALL_OBSERVERS)
def test_batch_of_n_equals_n_single_runs_bit_for_bit(name, options):
    rng = np.random.default_rng(7)
    n = 4
    x2_0 = rng.normal(scale=0.2, size=(n, 6))
    observer = make_observer(name, **options)
    _, batch, _, _ = simulate(observer, sine_gamma, 0.2, n=n, x2_0=x2_0)
    for b in range(n):

        def member_input(t, _n, b=b):
            return smooth_input(t, n)[b : b + 1]

        _, single, _, _ = simulate(
            observer, sine_gamma, 0.2, n=1, x2_0=x2_0[b : b + 1], u_fn=member_input
        )
        assert np.array_equal(batch[:, b : b + 1], single)


def test_registry_names_and_unknown_name():
    assert observer_names() == ("fto", "reduced", "dob", "none")
    with pytest.raises(
        UnknownNameError,
        match=r"unknown observer 'luenberger'; valid observers: fto, reduced, dob, none$",
    ):
        make_observer("luenberger")


@pytest.mark.parametrize(
    ("name", "options", "match"),
    [
        ("fto", {"l5": 1.0}, r"unknown fto option\(s\) \['l5'\]; valid options: gains, l1"),
        ("dob", {"bandwidth": 3.0}, r"unknown dob option\(s\) \['bandwidth'\].*bandwidth_rad_s"),
        ("reduced", {"gains": 1}, r"unknown reduced option\(s\) \['gains'\]"),
        ("none", {"x": 1}, r"unknown none option\(s\) \['x'\]; valid options: none"),
    ],
)
def test_unknown_options_are_named(name, options, match):
    with pytest.raises(ConfigError, match=match):
        make_observer(name, **options)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"l1": 0.0}, r"FTOGains.l1 = 0.0 is not allowed: the paper requires l1..l4 > 0"),
        ({"l2": -5.0}, r"FTOGains.l2 = -5.0 is not allowed: the paper requires l1..l4 > 0"),
        ({"l3": math.nan}, r"FTOGains.l3 = nan is not allowed: the paper requires l1..l4 > 0"),
        ({"l4": "1"}, r"FTOGains.l4 = '1' is not allowed"),
        (
            {"lambda1": 5.0, "lambda2": 3.0},
            r"lambda1 = 5.0, lambda2 = 3.0 are not allowed: "
            r"the paper requires 0 < lambda1 < lambda2",
        ),
        ({"lambda1": 0.0}, r"lambda1 = 0.0, lambda2 = 5.0 .* 0 < lambda1 < lambda2"),
        ({"lambda1": 5.0}, r"lambda1 = 5.0, lambda2 = 5.0 .* 0 < lambda1 < lambda2"),
    ],
)
def test_invalid_fto_gains_are_refused_with_the_constraint(kwargs, match):
    with pytest.raises(InvalidGain, match=match):
        FTOGains(**kwargs)
    with pytest.raises(InvalidGain, match=match):
        make_observer("fto", **kwargs)


def test_non_integer_lambdas_are_accepted():
    """sig^p is real for any p > 0, so the paper's odd-integer rule is not needed."""
    gains = FTOGains(lambda1=2.5, lambda2=4.0)
    assert gains.low_exponent == pytest.approx(0.625)


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: make_observer("fto", order=7), ConfigError, r"order = 7 is not allowed"),
        (lambda: make_observer("reduced", lipschitz=-1.0), ConfigError, r"lipschitz = -1.0"),
        (
            lambda: make_observer("reduced", form="implicit"),
            UnknownNameError,
            r"unknown reduced-observer form 'implicit'; valid forms: 'collapsed', 'direct'",
        ),
        (
            lambda: make_observer("dob", bandwidth_rad_s=0.0),
            InvalidGain,
            r"LinearDOB.bandwidth_rad_s = 0.0 is not allowed: it must be finite and > 0",
        ),
        (
            lambda: make_observer("fto", printed_eq22="yes"),
            ConfigError,
            r"printed_eq22 = 'yes' must be True or False",
        ),
    ],
)
def test_invalid_observer_options_are_refused(call, error, match):
    with pytest.raises(error, match=match):
        call()


@pytest.mark.parametrize(
    ("x2_0", "f_0", "g", "match"),
    [
        (np.zeros(6), np.zeros(6), G, r"x2_0 has shape \(6,\); an observer needs \(N, 6\)"),
        (np.zeros((2, 6)), np.zeros((1, 6)), G, r"f_0 has shape \(1, 6\); it must match"),
        (np.zeros((2, 6)), np.zeros((2, 6)), G[:4], r"g has shape \(4,\); an observer needs"),
    ],
)
def test_init_shapes_are_checked(x2_0, f_0, g, match):
    for name in observer_names():
        with pytest.raises(DimensionError, match=match):
            make_observer(name).init_state(x2_0, f_0, g)
