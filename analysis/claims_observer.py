"""The claims of the paper's Section 5.1 (the observer), judged on the observer runs."""

from __future__ import annotations

from aero_pin.analysis.claims_facts import (
    ScenarioFacts,
    change_at,
    channel_name,
    check_onset,
    events_text,
    facts_of,
    figure_text,
    worst_of,
)
from aero_pin.analysis.claims_rules import (
    CLOSE_TO_ZERO,
    COMPARISON_MARGIN,
    FORMULA_TOLERANCE,
    OUTSIDE,
    Claim,
    Tolerance,
    about,
    all_of,
    not_worse,
    over,
    percent_text,
)
from aero_pin.metrics.estimation import TRACKING_BAND
from aero_pin.observers import FTOGains, printed_eq20_bound_s, settling_bound_s
from aero_pin.scenarios import Scenario


def observer_claims(
    obs: dict,
    obs_clean: dict,
    sweep: dict,
    fto_vs_reduced_max: float,
    scenario: Scenario | ScenarioFacts,
    dob_sweep: dict | None = None,
    gains: FTOGains | None = None,
) -> list[Claim]:
    """Section 5.1 claims.

    Args:
        obs, obs_clean: metrics by observer name, with and without the noise.
        sweep: FTO metrics by differentiator Lipschitz constant L (with noise).
        fto_vs_reduced_max: the largest difference of the FTO's and the differentiator-only
            observer's estimates over the run.
        scenario: the scenario the observer runs used (``paper-observer``), or its facts.
        dob_sweep: ``{bandwidth: {"noise": metrics, "noise_free": metrics}}`` of the linear
            DOB; None: only the default DOB of ``obs``/``obs_clean``.
        gains: the FTO's gains (default :class:`FTOGains`).
    """
    facts = facts_of(scenario)
    abrupt = facts.abrupt_faults
    if not abrupt:
        raise ValueError(f"{facts.name} has no abrupt fault to time the observer by")
    if facts.arm_window_s is None:
        raise ValueError(f"{facts.name} has no arm term to time the observer by")
    arm_at = facts.arm_window_s[0]
    for label, m in [*obs.items(), *obs_clean.items()]:
        check_onset(m, facts, f"{facts.name}, {label}")
    fto, clean = obs["fto"], obs_clean["fto"]
    peak = max(change_at(fto, ch, t)["peak_error"] for ch, t in abrupt)
    after = max(change_at(clean, ch, t)["settled_error"] for ch, t in abrupt)
    track = worst_of([change_at(fto, ch, t)["tracking_time_s"] for ch, t in abrupt])
    track_by_l = {
        f"L = {lipschitz:g}": worst_of([change_at(m, ch, t)["tracking_time_s"] for ch, t in abrupt])
        for lipschitz, m in sweep.items()
    }
    arm = change_at(fto, "theta", arm_at)
    arm_clean = change_at(clean, "theta", arm_at)
    arm_by_l = {
        f"L = {lipschitz:g}": change_at(m, "theta", arm_at)["tracking_time_s"]
        for lipschitz, m in sweep.items()
    }
    gains = FTOGains() if gains is None else gains
    band = fto["channels"]["x"]["estimation"]["band"]
    sweep_text = ", ".join(f"{k}: {figure_text(v, 's')}" for k, v in track_by_l.items())
    arm_text = ", ".join(f"{k}: {figure_text(v, 's')}" for k, v in arm_by_l.items())
    readings = {"peak just after the jump": peak, "settled (noise-free)": after}
    arm_tol = all_of(
        {
            "tracking time": over("the differentiator L", about()),
            "settled error": about(0.0, CLOSE_TO_ZERO),
        }
    )
    noise, rate = facts.noise_bound["theta"], facts.noise_rate_hz
    arm_value = facts.arm_term_at_start
    arm_jump = "" if arm_value is None else f" jumps to {arm_value:.2g} at {arm_at:g} s;"
    printed, lemma1 = printed_eq20_bound_s(gains), settling_bound_s(gains)
    return [
        Claim(
            "obs-max-error",
            "5.1",
            "For an abrupt actuator fault, the maximum observation error of the observer "
            "proposed in this paper is about 0.08",
            "0.08",
            f"peak {peak:.3f} just after the jump; {after:.2g} settled (last second before the "
            "next change, noise-free)",
            f"Two readings of 'maximum observation error', each against 0.08: the peak "
            f"|gamma_hat - gamma| just after the jump (measured on {events_text(abrupt)}, "
            "with noise) "
            "and the error once settled. An abrupt fault makes gamma jump, and a causal "
            "observer sampled at 1 kHz cannot jump with it: its peak error is the jump itself. "
            "Once converged, the error is far below 0.08. The readings straddling 0.08 would "
            "make it depend on the reading; neither gives it.",
            0.08,
            readings,
            over("the reading of 'maximum observation error'", about()),
        ),
        Claim(
            "obs-tracking-time",
            "5.1",
            "the fault information of the system can be accurately tracked in about 1.3 s",
            "1.3 s",
            f"{figure_text(track, 's')} (differentiator L = 50, default); sweep {sweep_text}",
            f"Time from the abrupt fault until |gamma_hat - gamma| stays within {band:g} "
            f"(worst of {events_text(abrupt)}, with noise), at each differentiator L tried. The "
            "paper's observer collapses to its differentiator (see obs-gains-no-effect), "
            "whose gain it never gives: if the sweep's times straddle 1.3 s +- 25 %, the "
            "tracking time is set by that unstated gain.",
            1.3,
            track_by_l,
            over("the differentiator L", about()),
        ),
        Claim(
            "obs-arm-tracking",
            "5.1",
            "For the internal disturbance of the manipulator moving in the 8th to 11th seconds, "
            "the observer proposed in this paper is about 0.5 s, and the observation error is "
            "close to zero",
            "0.5 s, error ~ 0",
            f"{figure_text(arm['tracking_time_s'], 's')} with noise, "
            f"{figure_text(arm_clean['tracking_time_s'], 's')} noise-free; settled error "
            f"{arm_clean['settled_error']:.2g} noise-free, {arm['settled_error']:.2g} with "
            f"noise; sweep {arm_text}",
            f"The lumped arm term (eq. 40){arm_jump} tracking time on pitch as above, at each "
            f"differentiator L (with noise), against 0.5 s +- 25 %. 'Close to zero' is taken "
            f"as a settled error within {CLOSE_TO_ZERO:g}, judged noise-free: the scenario's "
            f"noise (D = {noise:g} held at {rate:g} Hz) cannot be followed by any observer. "
            "Both parts must hold.",
            {"tracking time": 0.5, "settled error": 0.0},
            {"tracking time": arm_by_l, "settled error": arm_clean["settled_error"]},
            arm_tol,
        ),
        _ref35_claim(obs, obs_clean, abrupt, dob_sweep),
        Claim(
            "obs-gains-no-effect",
            "3, 5.1",
            "l1 = 0.02, l2 = 5, l3 = 1.5, l4 = 1, lambda1 = 3, lambda2 = 5 (the observer's "
            "design gains)",
            "gains shape the estimate",
            f"FTO and the differentiator-only observer differ by at most "
            f"{fto_vs_reduced_max:.2g} over the run",
            f"The gains count as shaping the estimate if the FTO's estimate differs from the "
            f"differentiator-only observer's by more than the tracking band {TRACKING_BAND:g} "
            "somewhere (a smaller difference is invisible to every estimation metric). The "
            "error system (17) starts at zero and stays there, so l2, l3, l4, lambda1 and "
            "lambda2 have no effect: the observer reduces to Levant's differentiator of X_e "
            "(docs/design.md 3.7). What remains is closed-loop feedback of the tiny "
            "discretisation difference.",
            0.0,
            fto_vs_reduced_max,
            Tolerance(OUTSIDE, absolute=TRACKING_BAND),
        ),
        Claim(
            "obs-finite-time-bound",
            "3 (eq. 20)",
            "T_x = (lambda2 - lambda1)/(2 rho1 lambda2) + (lambda2 - lambda1)/(2 rho2 lambda1)",
            f"{printed:.3f} s",
            f"{lemma1:.3f} s (Lemma 1 applied correctly)",
            "The printed bound against Lemma 1's, within the formula tolerance. Lemma 1 with "
            "p = (lambda1 + lambda2)/(2 lambda2), q = (lambda1 + lambda2)/(2 lambda1) gives "
            "2 lambda2/(rho1 (lambda2 - lambda1)) + 2 lambda1/(rho2 (lambda2 - lambda1)); the "
            "printed bound is inverted and is already exceeded from an initial error of 0.2 "
            "(tests/test_observers.py).",
            printed,
            lemma1,
            about(FORMULA_TOLERANCE),
        ),
    ]


def _ref35_claim(obs: dict, obs_clean: dict, abrupt, dob_sweep: dict | None) -> Claim:
    if dob_sweep is None:
        dob_sweep = {"default": {"noise": obs["dob"], "noise_free": obs_clean["dob"]}}

    def rms(m: dict, ch: str) -> float:
        return m["channels"][ch]["estimation"]["rms_error_after_1s"]

    def track(m: dict) -> float | None:
        return worst_of([change_at(m, ch, t)["tracking_time_s"] for ch, t in abrupt])

    fto, fto_clean = obs["fto"], obs_clean["fto"]
    by_bandwidth = {}
    for bw, runs in dob_sweep.items():
        label = bw if isinstance(bw, str) else f"{bw:g} rad/s"
        by_bandwidth[label] = {
            **{
                f"{channel_name(ch)} RMS error": [rms(fto, ch), rms(runs["noise"], ch)]
                for ch in ("x", "theta")
            },
            "tracking time (noise-free)": [track(fto_clean), track(runs["noise_free"])],
        }
    inner = all_of(
        {name: not_worse(margin=COMPARISON_MARGIN) for name in next(iter(by_bandwidth.values()))}
    )
    tol = over("the comparison observer's bandwidth", inner)
    figures = "; ".join(
        f"DOB {bw}: "
        + ", ".join(
            f"{name} {figure_text(p, '')} vs {figure_text(b, '')}" for name, (p, b) in parts.items()
        )
        for bw, parts in by_bandwidth.items()
    )
    return Claim(
        "obs-vs-ref35",
        "5.1",
        "The simulation results of the observer described in reference [35] indicate large "
        "observation errors, and there is a certain delay",
        "larger error, delay",
        f"FTO vs DOB: {figures} (tracking times in s)",
        "Reference [35]'s observer is not given; the toolkit compares a linear first-order "
        "disturbance observer, at several bandwidths. The claim holds at a bandwidth when the "
        f"DOB's RMS error (x and pitch, with noise) and its noise-free tracking time after the "
        f"abrupt faults both exceed the FTO's by more than {percent_text(COMPARISON_MARGIN)}. "
        "It holds at "
        "a low bandwidth and not at the default 10 rad/s if the verdict is 'depends'.",
        None,
        by_bandwidth,
        tol,
    )
