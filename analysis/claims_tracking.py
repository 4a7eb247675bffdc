"""The claims of the paper's Section 5.2 (tracking), and the reaching-time formula's."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from aero_pin.analysis.claims_comparison import comparison_claims
from aero_pin.analysis.claims_facts import (
    EXPERIMENTS,
    POSITION,
    ScenarioFacts,
    channel_value,
    check_onset,
    facts_of,
    figure_text,
    worst_of,
)
from aero_pin.analysis.claims_rules import (
    FORMULA_TOLERANCE,
    Claim,
    about,
    all_of,
    percent_text,
)
from aero_pin.control import NFTSMC, NFTSMCGains
from aero_pin.control.reaching_law import (
    nu_from_s0,
    reaching_time,
    reaching_time_eq11,
    reaching_time_eq34,
)
from aero_pin.metrics.signals import REACHED_FRACTION
from aero_pin.params import CHANNELS
from aero_pin.scenarios import Scenario

PAPER_EVENT_S = 10.0
"""The paper's "at the 10th s" [s] (Section 5.2)."""


def _time_to_band(s0: float, band: float, gains: NFTSMCGains, i: int, zeta: float) -> float:
    """Closed-form time for law (10) with ``zeta`` to bring s from s0 to |s| = band [s]:
    ``t(s0) - t(band)`` with Phi's nu fixed from s0, as in a run."""
    kw = {"k": gains.k[i], "alpha": gains.alpha[i], "eta": gains.eta[i], "zeta": zeta}
    nu0 = nu_from_s0(np.asarray(s0), alpha=gains.alpha[i], sigma=gains.sigma)
    whole = reaching_time(np.asarray(s0), nu=nu0, **kw)
    tail = reaching_time(np.asarray(band), nu=nu0, **kw)
    return float(whole - tail)


def _reaching_claim(printed_exp1: dict, facts: ScenarioFacts) -> Claim:
    g = NFTSMCGains.paper_table2()
    i = CHANNELS.index("x")
    e0, e_dot0 = facts.initial_error["x"], facts.initial_error_rate["x"]
    e = np.zeros((1, len(CHANNELS)))
    e_dot = np.zeros_like(e)
    e[0, i], e_dot[0, i] = e0, e_dot0
    s0 = float(NFTSMC(g).sliding_variable(e, e_dot)[0, i])
    band = REACHED_FRACTION * abs(s0)
    alpha, zeta = float(g.alpha[i]), float(g.zeta[i])
    beta0 = abs(s0) ** (1.0 - alpha)
    # Eq. (11) is law (10)'s exact time with zeta (1-alpha)^2 in place of zeta, eq. (34) with
    # zeta (1-alpha) |s0|^(1-alpha): read so, each gives a time to the same band.
    effective = {"eq. 11": zeta * (1.0 - alpha) ** 2, "eq. 34": zeta * (1.0 - alpha) * beta0}
    claimed = {name: _time_to_band(s0, band, g, i, z) for name, z in effective.items()}
    corrected_zero = float(
        reaching_time(np.asarray(s0), k=g.k[i], alpha=alpha, eta=g.eta[i], zeta=zeta, sigma=g.sigma)
    )
    corrected = _time_to_band(s0, band, g, i, zeta)
    kw = {"k": g.k[i], "alpha": alpha, "eta": g.eta[i], "zeta": zeta, "sigma": g.sigma}
    printed = {
        "eq. 11": float(reaching_time_eq11(np.asarray(s0), **kw)),
        "eq. 34": float(reaching_time_eq34(np.asarray(s0), **kw)),
    }
    simulated = channel_value(printed_exp1, "x", "reaching_time_s")
    start = "from rest" if e_dot0 == 0.0 else f"at rate {e_dot0:g} m/s"
    return Claim(
        "reaching-time-formula",
        "2 (eq. 11), 4 (eq. 34)",
        "t_r = |s0|^(1-alpha)/(k(1-alpha)) [eta + xi (1-alpha)^2 sigma ln(1 + 1/sigma)]",
        ", ".join(
            f"{name}: {printed[name]:.4f} s ({claimed[name]:.4f} s to the band)" for name in claimed
        ),
        f"simulated {figure_text(simulated, 's', 4)} (printed law (27), {facts.name}, x); law (10) "
        f"integrated: {corrected:.4f} s to the band, {corrected_zero:.4f} s to zero",
        f"Like with like: the simulated reaching time is the first time |s| <= "
        f"{REACHED_FRACTION:g} |s0| (or s changes sign), so every closed form is evaluated to "
        "that band, t(s0) - t(band) with Phi's nu fixed from s0; eq. (11) and (34) are read as "
        "law (10)'s exact time with their zeta factors (zeta (1-alpha)^2 and zeta (1-alpha) "
        "|s0|^(1-alpha)). Each must be within the formula tolerance of the simulated time. "
        f"Table 2's x gains, s0 = {s0:.4f} (x error {e0:g} m {start}), sigma = {g.sigma:g} "
        "(not given). Integrating the reaching law (10) gives |s0|^(1-alpha)/(k(1-alpha)) "
        "[eta + zeta sigma ln(1 + 1/sigma)]; eqs. (11) and (34) disagree with it and with each "
        "other (tests/test_reaching_law.py).",
        claimed,
        {name: simulated for name in claimed},
        all_of({name: about(FORMULA_TOLERANCE) for name in claimed}),
    )


def _tracking_figures(m: dict) -> dict:
    return {
        "pitch_settle": channel_value(m, "theta", "settling_time_s"),
        "position_settle": worst_of([channel_value(m, c, "settling_time_s") for c in POSITION]),
        "pitch_recovery": channel_value(m, "theta", "recovery_time_s"),
        "pitch_peak": channel_value(m, "theta", "peak_deviation_after_onset"),
        "position_recovery": worst_of([channel_value(m, c, "recovery_time_s") for c in POSITION]),
    }


def tracking_claims(
    runs: dict, smc_sweep: dict, scenarios: Mapping[str, Scenario | ScenarioFacts]
) -> list[Claim]:
    """Section 5.2 claims.

    Args:
        runs: ``runs[scenario][label]`` metrics of both experiments.
        smc_sweep: SMC metrics on experiment 1 by gain-setting label.
        scenarios: the scenarios (or their facts) the runs used, by name.
    """
    proposed, baseline = "nftsmc + fto", "smc + none"
    facts = {name: facts_of(scenarios[name]) for name in EXPERIMENTS}
    for name in EXPERIMENTS:
        for label, m in runs[name].items():
            check_onset(m, facts[name], f"{name}, {label}")
    exp = {name: _tracking_figures(runs[name][proposed]) for name in EXPERIMENTS}
    e1, e2 = exp["paper-exp1"], exp["paper-exp2"]
    f1 = facts["paper-exp1"]
    onset = figure_text(f1.onset_s, "s")
    loss = f"{percent_text(f1.max_loss)} loss"
    event = any(abs(t - PAPER_EVENT_S) < 1e-9 for times in f1.changes.values() for t in times)
    event_text = (
        f"{f1.name} has a change at {PAPER_EVENT_S:g} s"
        if event
        else f"{f1.name} has no event at {PAPER_EVENT_S:g} s"
    )

    def both(key: str, unit: str) -> str:
        return f"exp1 {figure_text(e1[key], unit)}, exp2 {figure_text(e2[key], unit)}"

    claims = [
        Claim(
            "exp1-attitude-settling",
            "5.2",
            "the proposed method enables the attitude tracking curve to reach a steady state in "
            "about 1.7 s",
            "1.7 s",
            both("pitch_settle", "s"),
            f"2 % settling time of pitch before the fault at {onset} (NFTSMC standard form + "
            "FTO, Table 2 gains), experiment 1.",
            1.7,
            e1["pitch_settle"],
            about(),
        ),
        Claim(
            "exp1-position-settling",
            "5.2",
            "the position tracking curve to reach a steady state in about 2.3 s",
            "2.3 s",
            both("position_settle", "s"),
            f"Worst 2 % settling time of x, y, z before {onset}, experiment 1.",
            2.3,
            e1["position_settle"],
            about(),
        ),
        Claim(
            "exp1-attitude-recovery",
            "5.2",
            "At the 8th s ... the attitude system was able to effectively handle the system fault "
            "and the manipulator disturbance action after about 1.5 s",
            "1.5 s",
            both("pitch_recovery", "s"),
            f"Time from {onset} until the pitch error stays within 1 mrad. With the observer "
            f"compensating, the {loss} and the lumped arm term barely move pitch.",
            1.5,
            e1["pitch_recovery"],
            about(),
        ),
        Claim(
            "exp1-attitude-amplitude",
            "5.2",
            "the maximum vibration amplitude of the curve was 0.0052 rad",
            "0.0052 rad",
            both("pitch_peak", "rad"),
            f"Largest |pitch error| after {onset}.",
            0.0052,
            e1["pitch_peak"],
            about(),
        ),
        Claim(
            "exp1-position-recovery",
            "5.2",
            "The position system was able to achieve stability after about 2.5 s",
            "2.5 s",
            both("position_recovery", "s"),
            f"Worst time from {onset} until x, y, z stay within 1 mm.",
            2.5,
            e1["position_recovery"],
            about(),
        ),
        Claim(
            "exp1-event-at-10s",
            "5.2",
            "At the 10th s, the attitude system was able to achieve stability in 1.2 s or so, and "
            "the maximum amplitude of the curve was 0.0036 rad; the position system was able to "
            "reach a steady state in 1.5 s",
            "1.2 s, 0.0036 rad, 1.5 s",
            f"peak pitch deviation after {onset}: {both('pitch_peak', 'rad')}",
            f"Judged on the amplitude, whatever the event: the largest |pitch error| after "
            f"the onset at {onset} against 0.0036 rad. The 1.2 s and 1.5 s need an event to be "
            f"timed from ({event_text}; Section 5.2 introduces faults and the arm motion at "
            "8 s only), so they are not judged.",
            0.0036,
            e1["pitch_peak"],
            about(),
        ),
    ]
    claims += comparison_claims(runs, smc_sweep, proposed, baseline, f1)
    claims.append(_reaching_claim(runs["paper-exp1"]["nftsmc-printed + fto"], f1))
    return claims
