"""The sweeps' and the fidelity study's metrics (aero_pin.metrics) on hand-made results whose
answers are worked out by hand: error norms, rotors at a limit, fault survival, the lumped
model's validity, metric gaps, the observer error after an onset."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aero_pin.exceptions import ConfigError
from aero_pin.metrics import (
    LumpedTolerance,
    RunErrors,
    SurvivalEnvelope,
    fault_survival,
    lumped_validity,
    metric_gaps,
    rms_error_after,
    rotor_saturation,
    run_errors,
)
from aero_pin.metrics.rotors import longest_true_run
from aero_pin.sim.result import SimResult
from aero_pin.sweep.points import ENVELOPE_DEFAULTS, VALIDITY_DEFAULTS

LIMITS = (np.zeros(4), np.full(4, 10.0))


def _result(x, t=None, v=None, extra=None, complete=True) -> SimResult:
    x = np.asarray(x, dtype=float)[:, None, :]
    t = np.arange(x.shape[0], dtype=float) if t is None else t
    zeros = np.zeros_like(x)
    v = zeros if v is None else np.asarray(v, dtype=float)[:, None, :]
    return SimResult(
        t, x, v, zeros, zeros, zeros, zeros, np.zeros((1, 6)), complete=complete, extra=extra or {}
    )


def _errors_run() -> SimResult:
    x = np.zeros((5, 6))
    x[2, :3] = (3.0, 4.0, 0.0)  # |p - p_d| = 5 m at t = 2 s
    x[3, 3:] = (0.3, 0.4, 1.2)  # tilt 0.5 rad, attitude error 1.3 rad at t = 3 s
    x[4, 2] = 1.0  # 1 m at the end
    thrust = np.full((5, 1, 4), 5.0)
    thrust[1:3, 0, 0] = 10.0  # rotor 1 at its upper limit at t = 1, 2 s
    thrust[4, 0, 1] = 0.0  # rotor 2 at its lower limit at t = 4 s, but lost then
    rho = np.ones((5, 1, 4))
    rho[4, 0, 1] = 0.0
    return _result(x, extra={"rotor_thrust_n": thrust, "rotor_effectiveness": rho})


def test_run_errors_are_the_norms_worked_out_by_hand():
    e = run_errors(_errors_run(), LIMITS)
    assert e.peak_position_error_m == pytest.approx(5.0, rel=1e-15)
    assert e.rms_position_error_m == pytest.approx(math.sqrt((25.0 + 1.0) / 5), rel=1e-15)
    assert e.final_position_error_m == pytest.approx(1.0, rel=1e-15)
    assert e.peak_attitude_error_rad == pytest.approx(1.3, rel=1e-15)
    assert e.rms_attitude_error_rad == pytest.approx(1.3 / math.sqrt(5), rel=1e-15)
    assert e.peak_tilt_rad == pytest.approx(0.5, rel=1e-15)
    assert e.peak_yaw_error_rad == pytest.approx(1.2, rel=1e-15)
    # the lost rotor at zero thrust does not count: 2 of 5 samples
    assert e.rotor_saturated_fraction == pytest.approx(0.4, rel=1e-15)
    late = run_errors(_errors_run(), LIMITS, from_s=2.0)
    assert late.rotor_saturated_fraction == pytest.approx(1 / 3, rel=1e-15)
    assert late.rms_position_error_m == pytest.approx(math.sqrt(26.0 / 3), rel=1e-15)
    assert list(late.as_dict())[-1] == "rotor_saturated_fraction"


def test_run_errors_need_the_thrust_limits_of_a_run_with_rotors_and_omit_the_column_without():
    with pytest.raises(ConfigError, match="rotor_thrust_n.*thrust_limits_n"):
        run_errors(_errors_run())
    bare = run_errors(_result(np.zeros((3, 6))))
    assert "rotor_saturated_fraction" not in bare.as_dict()
    assert list(bare.as_dict()) == [f for f in RunErrors.__dataclass_fields__][:8]


def test_a_diverged_value_is_none():
    x = np.zeros((3, 6))
    x[2, 0] = np.inf
    e = run_errors(_result(x, complete=False))
    assert e.peak_position_error_m is None and e.complete is False


def test_longest_run_of_true():
    assert longest_true_run(np.array([1, 1, 0, 1, 1, 1, 0], dtype=bool)) == 3
    assert longest_true_run(np.zeros(0, dtype=bool)) == 0


def test_rotor_saturation_over_every_member():
    thrust = np.full((4, 2, 3), 5.0)
    thrust[0, 0, 0] = 1e-7  # within 1e-6 N of the lower limit
    thrust[3, 1, 2] = 10.0 - 5e-7
    thrust[2, 1, 1] = 1e-5  # not within the margin
    result = SimResult(
        np.arange(4.0),
        *[np.zeros((4, 2, 6))] * 6,
        np.zeros((2, 6)),
        extra={"rotor_thrust_n": thrust},
    )
    sat = rotor_saturation(result, (np.zeros(3), np.full(3, 10.0)))
    assert sat.fraction_of_samples_saturated == pytest.approx(2 / 8, rel=1e-15)
    assert sat.thrust_min_n == 1e-7 and sat.thrust_max_n == 10.0 - 5e-7
    assert rotor_saturation(_result(np.zeros((3, 6))), LIMITS) is None


def _faulty_run() -> SimResult:
    """Onset at 1 s, logged every 0.1 s to 3 s: 5 cm off until 2 s, one tilt of 0.4 rad at
    1.5 s, a rotor pinned from 1.0 s to 1.6 s (7 samples), yawing at 0.2 rad/s."""
    n = 31
    t = 0.1 * np.arange(n)
    x, v = np.zeros((n, 6)), np.zeros((n, 6))
    x[:20, 0] = 0.05
    x[15, 4] = 0.4
    v[:, 5] = 0.2
    thrust = np.full((n, 1, 4), 5.0)
    thrust[10:17, 0, 2] = 10.0
    return _result(x, t=t, v=v, extra={"rotor_thrust_n": thrust})


def test_fault_survival_names_every_broken_limit_and_times_the_recovery():
    s = fault_survival(_faulty_run(), 1.0, SurvivalEnvelope(), LIMITS)
    assert s.survived is False
    assert s.reason == "tilt 0.4 rad > 0.35 rad; a rotor at a thrust limit for 0.7 s > 0.5 s"
    assert s.longest_pinned_s == pytest.approx(0.7, rel=1e-12)
    assert s.recovery_time_s == pytest.approx(1.0, rel=1e-12)  # back within 1 cm at 2 s
    assert s.final_yaw_rate_rad_s == pytest.approx(0.2, rel=1e-12)
    assert s.peak_position_error_m == pytest.approx(0.05, rel=1e-12)
    looser = SurvivalEnvelope(tilt_limit_rad=0.5, pinned_limit_s=0.8)
    ok = fault_survival(_faulty_run(), 1.0, looser, LIMITS)
    assert ok.survived is True and ok.reason is None


def test_survival_envelope_and_lumped_tolerance_refuse_non_positive_values():
    with pytest.raises(ConfigError, match="tilt_limit_rad = -1: need a number > 0"):
        SurvivalEnvelope(tilt_limit_rad=-1)
    with pytest.raises(ConfigError, match="relative_tolerance = 'big'"):
        LumpedTolerance(relative_tolerance="big")
    envelope = SurvivalEnvelope.from_options({"yaw_limit_rad": 0.1, "settle_s": 3.0})
    assert envelope.yaw_limit_rad == 0.1 and envelope.position_limit_m == 0.25


def test_the_study_defaults_hashed_into_every_point_key_are_unchanged():
    assert ENVELOPE_DEFAULTS == {
        "position_limit_m": 0.25,
        "tilt_limit_rad": 0.35,
        "yaw_limit_rad": 0.5,
        "pinned_limit_s": 0.5,
        "recovery_position_m": 0.01,
        "recovery_tilt_rad": 0.02,
    }
    assert VALIDITY_DEFAULTS == {
        "relative_tolerance": 0.2,
        "position_tolerance_m": 1e-3,
        "attitude_tolerance_rad": 1e-3,
        "open_loop_margin_s": 1.0,
    }


def _errors(peak_m, peak_rad, complete=True, rms_m=0.0, rms_rad=0.0) -> RunErrors:
    return RunErrors(complete, peak_m, rms_m, None, peak_rad, rms_rad, None, None)


def test_lumped_validity_ratio_is_the_gap_over_the_larger_allowance():
    tol = LumpedTolerance()
    truth = _errors(0.010, 0.004, rms_m=0.004, rms_rad=0.002)
    # position: 1.5 mm / max(20 % of 10 mm, 1 mm) = 0.75; attitude: 0.9 mrad / 1 mrad = 0.9
    v = lumped_validity(truth, _errors(0.0115, 0.0049, rms_m=0.005, rms_rad=0.001), tol)
    assert v.validity_ratio == pytest.approx(0.9, rel=1e-12) and v.valid is True
    assert v.gap_peak_position_m == pytest.approx(0.0015, rel=1e-12)
    assert v.gap_rms_position_m == pytest.approx(0.001, rel=1e-12)
    assert v.gap_rms_attitude_rad == pytest.approx(-0.001, rel=1e-12)
    # attitude 1.5 mrad / 1 mrad = 1.5
    bad = lumped_validity(truth, _errors(0.0115, 0.0055), tol)
    assert bad.validity_ratio == pytest.approx(1.5, rel=1e-12) and bad.valid is False
    # divergence is an outcome: both lost is valid, only the lumped plant lost is not
    both = lumped_validity(_errors(None, None, False), _errors(None, None, False), tol)
    assert both.valid is True and both.validity_ratio is None
    only = lumped_validity(truth, _errors(None, None, False), tol)
    assert only.valid is False and only.validity_ratio is None


def test_metric_gaps_difference_per_channel_and_keep_nones():
    other = {"x": {"a": 3.0, "b": None}, "y": {"a": 1.0, "b": 2.0}}
    reference = {"x": {"a": 1.0, "b": 4.0}, "y": {"a": 1.5, "b": 2.0}}
    assert metric_gaps(other, reference, ("x", "y"), ("a", "b")) == {
        "x": {"a": 2.0, "b": None},
        "y": {"a": -0.5, "b": 0.0},
    }


def test_rms_error_after_an_onset():
    t = np.arange(4.0)
    hat, true = np.array([1.0, -1.0, 2.0, 2.5]), np.array([0.0, 0.0, 0.0, 0.5])
    assert rms_error_after(t, hat, true, 2.0) == pytest.approx(2.0, rel=1e-15)
    assert rms_error_after(t, hat, true, 1.0) == pytest.approx(math.sqrt(3.0), rel=1e-15)
    assert rms_error_after(t, hat, true, 5.0) is None


def test_a_sweep_with_a_bad_study_tolerance_is_refused_before_it_runs():
    import dataclasses

    from aero_pin.sweep import load_sweep
    from aero_pin.sweep.points import study_options

    envelope = load_sweep("fault-envelope-coarse")
    bad = dataclasses.replace(envelope, study={"tilt_limit_rad": 0.0})
    with pytest.raises(ConfigError, match=r"\[study\] survival envelope tilt_limit_rad = 0.0"):
        study_options(bad)
    validity = load_sweep("validity-map-coarse")
    bad = dataclasses.replace(validity, study={"position_tolerance_m": -1e-3})
    with pytest.raises(ConfigError, match="lumped tolerance position_tolerance_m = -0.001"):
        study_options(bad)
    assert study_options(envelope)["tilt_limit_rad"] == 0.35
