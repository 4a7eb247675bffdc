"""The claims audit on hand-made metrics: every verdict flips when its measured input crosses
the claim's tolerance, and the claims read their times from the scenarios (no simulation)."""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import pytest

from aero_pin.analysis.claims_facts import CONTROLLED, scenario_facts
from aero_pin.analysis.claims_markdown import claims_markdown
from aero_pin.analysis.claims_observer import observer_claims
from aero_pin.analysis.claims_rules import (
    DEPENDS,
    NOT_REPRODUCED,
    OUTSIDE,
    REPRODUCED,
    Claim,
    Tolerance,
    about,
    all_of,
    judge,
    not_worse,
    over,
)
from aero_pin.analysis.claims_tracking import tracking_claims
from aero_pin.disturbances.effectiveness import PaperFaultSchedule, StepEffectiveness
from aero_pin.metrics.estimation import TRACKING_BAND
from aero_pin.metrics.report import change_times, onset_time
from aero_pin.metrics.tracking import ChannelTracking
from aero_pin.params import CHANNELS
from aero_pin.scenarios import load_scenario

R, N, D = REPRODUCED, NOT_REPRODUCED, DEPENDS
PROPOSED, BASELINE, PRINTED = "nftsmc + fto", "smc + none", "nftsmc-printed + fto"
EXPS = ("paper-exp1", "paper-exp2")


# -- synthetic metrics, shaped like aero_pin.metrics.result_metrics ------------------------


def _metrics(scenario, extra_changes=None, **channel_values) -> dict:
    """A ``result_metrics``-shaped dict for ``scenario``: tracking entries (the
    :class:`ChannelTracking` fields plus reaching, chattering, estimation), one estimation
    change per change time of the scenario (plus ``extra_changes[ch]``)."""
    extra_changes = extra_changes or {}
    channels = {}
    for ch, times in zip(CHANNELS, change_times(scenario), strict=True):
        entry = {name: 0.0 for name in ChannelTracking.__dataclass_fields__}
        entry |= {"settling_time_s": 1.0, "settling_time_5pct_s": 0.8, "recovery_time_s": 0.0}
        entry |= {"settling_time_before_onset_s": 1.0, "settling_time_after_onset_s": 9.0}
        entry |= {
            "reaching_time_s": 0.4,
            "reaching_time_formula_s": 0.5,
            "chattering_hf_rms": 0.01,
        }
        entry |= channel_values.get(ch, {})
        at = sorted(set(times) | set(extra_changes.get(ch, ())))
        entry["estimation"] = {
            "band": TRACKING_BAND,
            "max_abs_error": 1.0,
            "rms_error_after_1s": 0.03,
            "changes": [
                {
                    "at_s": float(t),
                    "settled_error": 0.0,
                    "peak_error": 0.1,
                    "tracking_time_s": 0.2,
                    "error_after_tracking": 0.04,
                }
                for t in at
            ],
        }
        channels[ch] = entry
    return {
        "complete": True,
        "status": "ok",
        "onset_s": onset_time(scenario),
        "metadata": {},
        "channels": channels,
    }


def _set_change(m: dict, ch: str, at_s: float, **values) -> None:
    for c in m["channels"][ch]["estimation"]["changes"]:
        if abs(c["at_s"] - at_s) < 1e-9:
            c.update(values)
            return
    raise KeyError(at_s)


def _set(m: dict, chs, **values) -> None:
    """Set channel metrics; ``settling_time_s`` here means the pre-onset settling time the
    claims read (``settling_time_before_onset_s``)."""
    if "settling_time_s" in values:
        values["settling_time_before_onset_s"] = values.pop("settling_time_s")
    for ch in chs:
        m["channels"][ch].update(values)


@pytest.fixture(scope="module")
def scenarios():
    return {name: load_scenario(name) for name in ("paper-observer", *EXPS)}


def _observer_bench(scenario, extra_changes=None) -> dict:
    """Observer inputs at which every Section 5.1 claim that can hold holds."""
    facts = scenario_facts(scenario)
    arm = facts.arm_window_s[0]

    def fto(clean: bool) -> dict:
        m = _metrics(scenario, extra_changes)
        for ch, t in facts.abrupt_faults:
            _set_change(m, ch, t, peak_error=0.08, tracking_time_s=0.2 if clean else 1.3)
            _set_change(m, ch, t, settled_error=0.08)
        _set_change(m, "theta", arm, tracking_time_s=0.5, settled_error=0.0)
        return m

    def dob(noise: bool) -> dict:
        m = _metrics(scenario, extra_changes)
        for ch in CHANNELS:
            m["channels"][ch]["estimation"]["rms_error_after_1s"] = 0.06
        for ch, t in facts.abrupt_faults:
            _set_change(m, ch, t, tracking_time_s=1.0)
        return m

    obs = {"fto": fto(False), "reduced": fto(False), "dob": dob(True)}
    clean = {"fto": fto(True), "reduced": fto(True), "dob": dob(False)}
    return {
        "obs": obs,
        "obs_clean": clean,
        "sweep": {lip: copy.deepcopy(obs["fto"]) for lip in (2.0, 50.0)},
        "fto_vs_reduced_max": 0.1,
        "scenario": scenario,
        "dob_sweep": {bw: {"noise": dob(True), "noise_free": dob(False)} for bw in (2.5, 10.0)},
    }


def _set_onset(bench: dict, onset: float) -> None:
    for m in [*bench["obs"].values(), *bench["obs_clean"].values()]:
        m["onset_s"] = onset


def _observer(bench: dict) -> dict[str, Claim]:
    return {c.id: c for c in observer_claims(**bench)}


def _tracking_bench(scenarios) -> dict:
    """Tracking inputs: the proposed method clearly better than the SMC everywhere."""

    def proposed(name):
        m = _metrics(scenarios[name])
        _set(m, ("x", "y", "z"), settling_time_s=2.3, recovery_time_s=2.5)
        _set(m, ("theta",), settling_time_s=1.7, recovery_time_s=1.5)
        _set(m, CONTROLLED, peak_deviation_after_onset=0.0052, chattering_hf_rms=0.01)
        return m

    def smc(name):
        m = _metrics(scenarios[name])
        _set(m, CONTROLLED, settling_time_s=3.0, recovery_time_s=None, overshoot_pct=2.0)
        _set(m, CONTROLLED, peak_deviation_after_onset=0.1, chattering_hf_rms=0.4)
        return m

    runs = {n: {PROPOSED: proposed(n), BASELINE: smc(n), PRINTED: proposed(n)} for n in EXPS}
    sweep = {label: smc("paper-exp1") for label in ("c x 0.5", "eps_sw x 30")}
    return {"runs": runs, "smc_sweep": sweep, "scenarios": scenarios}


def _tracking(bench: dict) -> dict[str, Claim]:
    return {c.id: c for c in tracking_claims(**bench)}


# -- the rules -------------------------------------------------------------------------------


def test_within_and_outside_rules():
    band = about()
    assert judge(band, 1.7, 1.7 * 1.24) == R
    assert judge(band, 1.7, 1.7 * 0.76) == R
    assert judge(band, 1.7, 1.7 * 1.26) == N
    assert judge(band, 2.5, None) == N  # never happened
    assert judge(band, 2.5, math.nan) == N
    near_zero = about(0.0, 0.005)
    assert judge(near_zero, 0.0, 0.0049) == R
    assert judge(near_zero, 0.0, 0.0051) == N
    differs = Tolerance(OUTSIDE, absolute=0.05)
    assert judge(differs, 0.0, 0.051) == R
    assert judge(differs, 0.0, 0.049) == N


def test_not_worse_rule_floors_nones_and_margin():
    rule = not_worse(resolution=0.1)
    assert judge(rule, None, {"a": {"x": [0.05, 0.0]}}) == R  # both below resolution
    assert judge(rule, None, {"a": {"x": [0.2, 0.15]}}) == N
    assert judge(rule, None, {"a": {"x": [0.2, None]}}) == R  # baseline never recovered
    assert judge(rule, None, {"a": {"x": [None, 0.3]}}) == N  # proposed never did
    margin = not_worse(margin=0.25)
    assert judge(margin, None, [0.03, 0.0376]) == R
    assert judge(margin, None, [0.03, 0.0374]) == N


def test_all_and_sweep_rules_combine_verdicts():
    band = about()
    both = all_of({"a": band, "b": band})
    assert judge(both, {"a": 1.0, "b": 2.0}, {"a": 1.1, "b": 2.1}) == R
    assert judge(both, {"a": 1.0, "b": 2.0}, {"a": 1.1, "b": 3.0}) == N
    sweep = over("L", band)
    assert judge(sweep, 1.3, {"L = 2": 1.2, "L = 50": 1.4}) == R
    assert judge(sweep, 1.3, {"L = 2": 1.2, "L = 50": 0.25}) == D  # straddles the band
    assert judge(sweep, 1.3, {"L = 2": 3.0, "L = 50": 0.25}) == N
    nested = all_of({"a": sweep, "b": band})
    assert judge(nested, {"a": 1.3, "b": 1.0}, {"a": {"1": 1.3, "2": 9.0}, "b": 1.0}) == D
    assert judge(nested, {"a": 1.3, "b": 1.0}, {"a": {"1": 1.3, "2": 9.0}, "b": 9.0}) == N
    with pytest.raises(ValueError):
        judge(sweep, 1.3, {})


def test_tolerance_round_trips_and_verdict_is_not_an_argument():
    tol = all_of({"t": over("L", about()), "e": about(0.0, 0.005)})
    assert Tolerance.from_dict(json.loads(json.dumps(tol.as_dict()))) == tol
    with pytest.raises(TypeError):
        Claim("id", "1", "q", "1", "1", "why", 1.0, 1.0, about(), verdict=R)
    with pytest.raises(ValueError):
        Tolerance("roughly")


def test_every_verdict_follows_from_the_numbers_in_claims_json(scenarios):
    bench = _observer_bench(scenarios["paper-observer"])
    claims = list(_observer(bench).values()) + list(_tracking(_tracking_bench(scenarios)).values())
    assert len(claims) == 16
    for c in claims:
        d = json.loads(json.dumps(c.as_dict(), allow_nan=False))
        tol = Tolerance.from_dict(d["tolerance"])
        assert d["rule"] == tol.rule
        assert judge(tol, d["claimed_value"], d["measured_value"]) == d["verdict"], c.id
    text = claims_markdown(claims)
    assert all(c.id in text and c.tolerance.describe() in text for c in claims)


# -- Section 5.1 claims ----------------------------------------------------------------------


def test_observer_bench_reproduces_what_can_be(scenarios):
    by_id = _observer(_observer_bench(scenarios["paper-observer"]))
    for cid in ("obs-max-error", "obs-tracking-time", "obs-arm-tracking", "obs-vs-ref35"):
        assert by_id[cid].verdict == R, cid
    assert by_id["obs-gains-no-effect"].verdict == R
    assert by_id["obs-finite-time-bound"].verdict == N  # the printed eq. 20 is inverted


@pytest.mark.parametrize(
    ("peak", "settled", "verdict"),
    [(0.099, 0.08, R), (0.101, 0.08, D), (0.101, 0.059, N), (0.061, 0.061, R)],
)
def test_obs_max_error_over_its_two_readings(scenarios, peak, settled, verdict):
    bench = _observer_bench(scenarios["paper-observer"])
    facts = scenario_facts(scenarios["paper-observer"])
    for ch, t in facts.abrupt_faults:
        _set_change(bench["obs"]["fto"], ch, t, peak_error=peak)
        _set_change(bench["obs_clean"]["fto"], ch, t, settled_error=settled)
    assert _observer(bench)["obs-max-error"].verdict == verdict


@pytest.mark.parametrize(
    ("times", "verdict"), [((1.62, 1.62), R), ((1.63, 1.63), N), ((1.3, 1.7), D)]
)
def test_obs_tracking_time_over_the_lipschitz_sweep(scenarios, times, verdict):
    bench = _observer_bench(scenarios["paper-observer"])
    facts = scenario_facts(scenarios["paper-observer"])
    for m, t_track in zip(bench["sweep"].values(), times, strict=True):
        for ch, t in facts.abrupt_faults:
            _set_change(m, ch, t, tracking_time_s=t_track)
    assert _observer(bench)["obs-tracking-time"].verdict == verdict


@pytest.mark.parametrize(
    ("times", "settled", "verdict"),
    [
        ((0.62, 0.38), 0.0049, R),
        ((0.63, 0.63), 0.0, N),
        ((0.5, 0.5), 0.0051, N),
        ((0.5, 0.63), 0.0, D),
        ((0.5, 0.63), 0.0051, N),
    ],
)
def test_obs_arm_tracking_time_and_error(scenarios, times, settled, verdict):
    bench = _observer_bench(scenarios["paper-observer"])
    arm = scenario_facts(scenarios["paper-observer"]).arm_window_s[0]
    for m, t_track in zip(bench["sweep"].values(), times, strict=True):
        _set_change(m, "theta", arm, tracking_time_s=t_track)
    _set_change(bench["obs_clean"]["fto"], "theta", arm, settled_error=settled)
    assert _observer(bench)["obs-arm-tracking"].verdict == verdict


@pytest.mark.parametrize(("rms", "verdict"), [((0.0376, 0.0376), R), ((0.06, 0.0374), D)])
def test_obs_vs_ref35_over_the_dob_bandwidths(scenarios, rms, verdict):
    bench = _observer_bench(scenarios["paper-observer"])
    for runs, value in zip(bench["dob_sweep"].values(), rms, strict=True):
        runs["noise"]["channels"]["x"]["estimation"]["rms_error_after_1s"] = value
    assert _observer(bench)["obs-vs-ref35"].verdict == verdict
    for runs in bench["dob_sweep"].values():  # no delay at any bandwidth
        for ch, t in scenario_facts(scenarios["paper-observer"]).abrupt_faults:
            _set_change(runs["noise_free"], ch, t, tracking_time_s=0.2)
    assert _observer(bench)["obs-vs-ref35"].verdict == N


@pytest.mark.parametrize(("gap", "verdict"), [(0.051, R), (0.049, N)])
def test_obs_gains_effect_needs_a_visible_difference(scenarios, gap, verdict):
    bench = _observer_bench(scenarios["paper-observer"]) | {"fto_vs_reduced_max": gap}
    assert _observer(bench)["obs-gains-no-effect"].verdict == verdict


def test_obs_finite_time_bound_is_a_function_of_its_numbers(scenarios):
    claim = _observer(_observer_bench(scenarios["paper-observer"]))["obs-finite-time-bound"]
    inside = dataclasses.replace(claim, measured_value=claim.claimed_value * 1.049)
    outside = dataclasses.replace(claim, measured_value=claim.claimed_value * 1.051)
    assert (inside.verdict, outside.verdict) == (R, N)


# -- Section 5.2 claims ----------------------------------------------------------------------


ABOUT_CLAIMS = [
    ("exp1-attitude-settling", ("theta",), "settling_time_before_onset_s", 1.7),
    ("exp1-position-settling", ("x", "y", "z"), "settling_time_before_onset_s", 2.3),
    ("exp1-attitude-recovery", ("theta",), "recovery_time_s", 1.5),
    ("exp1-attitude-amplitude", ("theta",), "peak_deviation_after_onset", 0.0052),
    ("exp1-position-recovery", ("x", "y", "z"), "recovery_time_s", 2.5),
    ("exp1-event-at-10s", ("theta",), "peak_deviation_after_onset", 0.0036),
]


@pytest.mark.parametrize(("cid", "chs", "key", "claimed"), ABOUT_CLAIMS)
@pytest.mark.parametrize(("factor", "verdict"), [(1.24, R), (0.76, R), (1.26, N), (0.74, N)])
def test_about_claims_flip_at_25_percent(scenarios, cid, chs, key, claimed, factor, verdict):
    bench = _tracking_bench(scenarios)
    _set(bench["runs"]["paper-exp1"][PROPOSED], chs, **{key: claimed * factor})
    assert _tracking(bench)[cid].verdict == verdict


def test_a_position_claim_takes_the_worst_channel(scenarios):
    bench = _tracking_bench(scenarios)
    _set(bench["runs"]["paper-exp1"][PROPOSED], ("z",), settling_time_s=2.3 * 1.3)
    assert _tracking(bench)["exp1-position-settling"].verdict == N
    _set(bench["runs"]["paper-exp1"][PROPOSED], ("y",), recovery_time_s=None)
    assert _tracking(bench)["exp1-position-recovery"].verdict == N


def test_settling_claims_read_the_before_onset_settling_time(scenarios):
    bench = _tracking_bench(scenarios)
    exp1 = bench["runs"]["paper-exp1"][PROPOSED]
    exp1["channels"]["theta"]["settling_time_s"] = 9.0  # whole run: the fault re-settles
    assert _tracking(bench)["exp1-attitude-settling"].verdict == R  # not read
    _set(exp1, ("theta",), settling_time_before_onset_s=None)
    assert _tracking(bench)["exp1-attitude-settling"].verdict == N


COMPARISONS = [
    ("vs-smc-overshoot-settling", "settling_time_s"),
    ("vs-smc-overshoot-settling", "overshoot_pct"),
    ("vs-smc-chattering", "chattering_hf_rms"),
    ("vs-smc-fault-recovery", "recovery_time_s"),
    ("vs-smc-fault-recovery", "peak_deviation_after_onset"),
]


def _smc_value(key: str, better: bool):
    """An SMC figure just better (or just worse) than the proposed bench value, outside the
    metric's resolution."""
    proposed = {
        "settling_time_s": 2.3,
        "overshoot_pct": 0.15,
        "chattering_hf_rms": 0.01,
        "recovery_time_s": 2.5,
        "peak_deviation_after_onset": 0.0052,
    }[key]
    if key == "overshoot_pct":
        return 0.0 if better else 0.2
    return proposed * (0.99 if better else 1.01)


@pytest.mark.parametrize(("cid", "key"), COMPARISONS)
def test_comparison_claims_flip_and_straddle(scenarios, cid, key):
    bench = _tracking_bench(scenarios)
    if key == "overshoot_pct":  # the proposed overshoots 0.15 %, above the 0.1 % resolution
        for name in EXPS:
            _set(bench["runs"][name][PROPOSED], CONTROLLED, overshoot_pct=0.15)

    def smc(m, better):
        _set(m, ("z",), **{key: _smc_value(key, better)})

    assert _tracking(bench)[cid].verdict == R  # SMC worse everywhere
    smc(bench["smc_sweep"]["eps_sw x 30"], better=True)
    assert _tracking(bench)[cid].verdict == D  # one SMC setting beats it
    for name in EXPS:
        smc(bench["runs"][name][BASELINE], better=True)
    for m in bench["smc_sweep"].values():
        smc(m, better=True)
    assert _tracking(bench)[cid].verdict == N  # every setting beats it
    assert _tracking(bench)[cid].measured_value["eps_sw x 30"]


def test_comparison_ignores_differences_below_the_resolution(scenarios):
    bench = _tracking_bench(scenarios)
    for m in [*(bench["runs"][n][BASELINE] for n in EXPS), *bench["smc_sweep"].values()]:
        _set(m, CONTROLLED, peak_deviation_after_onset=0.0009, recovery_time_s=None)
    for n in EXPS:
        _set(bench["runs"][n][PROPOSED], CONTROLLED, peak_deviation_after_onset=0.001)
    assert _tracking(bench)["vs-smc-fault-recovery"].verdict == R
    for n in EXPS:
        _set(bench["runs"][n][PROPOSED], ("z",), peak_deviation_after_onset=0.0011)
    assert _tracking(bench)["vs-smc-fault-recovery"].verdict == N


def test_reaching_time_formula_flips_at_the_formula_tolerance(scenarios):
    bench = _tracking_bench(scenarios)
    claimed = _tracking(bench)["reaching-time-formula"].claimed_value
    mid = 0.5 * (claimed["eq. 11"] + claimed["eq. 34"])
    printed = bench["runs"]["paper-exp1"][PRINTED]
    _set(printed, ("x",), reaching_time_s=mid)
    assert _tracking(bench)["reaching-time-formula"].verdict == R
    _set(printed, ("x",), reaching_time_s=max(claimed.values()) * 1.06)
    assert _tracking(bench)["reaching-time-formula"].verdict == N
    _set(printed, ("x",), reaching_time_s=None)
    assert _tracking(bench)["reaching-time-formula"].verdict == N


# -- scenario facts --------------------------------------------------------------------------


def test_facts_come_from_the_scenarios(scenarios):
    obs = scenario_facts(scenarios["paper-observer"])
    assert obs.abrupt_faults == (("x", 6.0), ("theta", 4.0))
    assert obs.arm_window_s == (8.0, 11.0)
    assert obs.arm_term_at_start == pytest.approx(-0.09)
    exp1 = scenario_facts(scenarios["paper-exp1"])
    assert exp1.onset_s == 8.0
    assert exp1.max_loss == pytest.approx(0.1)
    assert exp1.initial_error["x"] == pytest.approx(0.4)


def test_moving_the_fault_onset_moves_the_times_the_observer_claims_read(scenarios):
    original = scenarios["paper-observer"]
    moved = dataclasses.replace(
        original,
        fault_schedule=PaperFaultSchedule(
            onset_s=(5.0, math.inf, math.inf, math.inf, 3.0, math.inf)
        ),
    )
    extra = {"x": (5.0,), "theta": (3.0,)}
    bench = _observer_bench(original, extra)  # the metrics hold changes at 6/4 s and 5/3 s
    for m in bench["sweep"].values():  # at 5 s and 3 s, the tracking time is far off 1.3 s
        _set_change(m, "x", 5.0, tracking_time_s=4.0)
        _set_change(m, "theta", 3.0, tracking_time_s=4.0)
    assert _observer(bench)["obs-tracking-time"].verdict == R
    with pytest.raises(ValueError, match="onset"):  # metrics of the original run
        _observer(bench | {"scenario": moved})
    _set_onset(bench, 3.0)
    by_id = _observer(bench | {"scenario": moved})
    assert by_id["obs-tracking-time"].verdict == N
    assert "x at 5 s and pitch at 3 s" in by_id["obs-tracking-time"].why
    without = _observer_bench(original)  # no change at 5 s in these metrics
    _set_onset(without, 3.0)
    with pytest.raises(KeyError, match="no change at 5 s"):
        _observer(without | {"scenario": moved})


def test_moving_the_arm_window_moves_the_arm_claim(scenarios):
    original = scenarios["paper-observer"]
    moved = dataclasses.replace(original, arm_term_start_s=7.0)
    bench = _observer_bench(original, {"theta": (7.0,)})
    for m in bench["sweep"].values():
        _set_change(m, "theta", 7.0, tracking_time_s=2.0)
    assert _observer(bench)["obs-arm-tracking"].verdict == R
    assert _observer(bench | {"scenario": moved})["obs-arm-tracking"].verdict == N


def test_tracking_claims_follow_the_scenario_onset_and_initial_error(scenarios):
    exp1 = scenarios["paper-exp1"]
    early = dataclasses.replace(
        exp1, fault_schedule=StepEffectiveness(6.0, 0.9), arm_term_start_s=6.0
    )
    bench = _tracking_bench(scenarios)
    with pytest.raises(ValueError, match="onset"):  # metrics of the 8 s run, scenario at 6 s
        _tracking(bench | {"scenarios": scenarios | {"paper-exp1": early}})
    for m in bench["runs"]["paper-exp1"].values():
        m["onset_s"] = 6.0
    by_id = _tracking(bench | {"scenarios": scenarios | {"paper-exp1": early}})
    assert "before the fault at 6 s" in by_id["exp1-attitude-settling"].why
    assert "no event at 10 s" in by_id["exp1-event-at-10s"].why

    at_ten = dataclasses.replace(exp1, fault_schedule=StepEffectiveness(10.0, 0.8))
    at_ten = dataclasses.replace(at_ten, arm_term=None)
    bench = _tracking_bench(scenarios)
    for m in bench["runs"]["paper-exp1"].values():
        m["onset_s"] = 10.0
    by_id = _tracking(bench | {"scenarios": scenarios | {"paper-exp1": at_ten}})
    assert "has a change at 10 s" in by_id["exp1-event-at-10s"].why
    assert "20 % loss" in by_id["vs-smc-fault-recovery"].why

    closer = dataclasses.replace(exp1, x0=(0.2, *exp1.x0[1:]))
    base = _tracking(_tracking_bench(scenarios))["reaching-time-formula"].claimed_value
    moved = _tracking(
        _tracking_bench(scenarios) | {"scenarios": scenarios | {"paper-exp1": closer}}
    )
    assert moved["reaching-time-formula"].claimed_value["eq. 11"] < base["eq. 11"]
