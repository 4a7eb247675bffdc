"""The paper's comparisons of its method with sliding-mode control (Section 5.2), judged at
every SMC gain setting tried."""

from __future__ import annotations

from aero_pin.analysis.claims_facts import (
    CONTROLLED,
    EXPERIMENTS,
    ScenarioFacts,
    channel_value,
    figure_text,
)
from aero_pin.analysis.claims_rules import (
    Claim,
    all_of,
    not_worse,
    over,
    percent_text,
    settings_text,
)

RESOLUTION = {
    "overshoot_pct": 0.1,
    "peak_deviation_after_onset": 1e-3,
    "settling_time_s": 0.0,
    "recovery_time_s": 0.0,
    "chattering_hf_rms": 0.0,
}
"""Below these, two values count as equal in a comparison (the metrics' own resolution:
the 1 mm / 1 mrad recovery band; an overshoot under 0.1 % of the step)."""


def comparison_claims(
    runs: dict, smc_sweep: dict, proposed: str, baseline: str, facts: ScenarioFacts
) -> list[Claim]:
    """The proposed method against the SMC baseline, at the default SMC gains on both
    experiments and at every swept SMC setting on experiment 1 (``facts``: its facts)."""

    def table(key: str, ours: dict, theirs: dict) -> dict:
        return {
            ch: [channel_value(ours, ch, key), channel_value(theirs, ch, key)] for ch in CONTROLLED
        }

    def settings(keys: dict[str, str]) -> dict:
        """``{setting: {part: {experiment: {channel: [proposed, baseline]}}}}``."""
        out = {
            "default gains": {
                part: {
                    name[-4:]: table(key, runs[name][proposed], runs[name][baseline])
                    for name in EXPERIMENTS
                }
                for part, key in keys.items()
            }
        }
        for label, m in smc_sweep.items():
            out[label] = {
                part: {"exp1": table(key, runs["paper-exp1"][proposed], m)}
                for part, key in keys.items()
            }
        return out

    def text(rows_by_exp: dict, unit: str) -> str:
        return "; ".join(
            f"{exp}: "
            + ", ".join(
                f"{ch} {figure_text(p, unit)} vs {figure_text(b, unit)}"
                for ch, (p, b) in rows.items()
            )
            for exp, rows in rows_by_exp.items()
        )

    def claim(cid, quote, claimed, keys: dict[str, str], measured_fn, why) -> Claim:
        parts = {part: not_worse(RESOLUTION[key]) for part, key in keys.items()}
        by_setting = settings(keys)
        if len(parts) == 1:
            ((part, inner),) = parts.items()
            by_setting = {s: v[part] for s, v in by_setting.items()}
        else:
            inner = all_of(parts)
        sweep = {s: v for s, v in by_setting.items() if s != "default gains"}
        measured = f"{measured_fn(by_setting['default gains'])}. SMC gain sweep ({facts.name}): "
        measured += settings_text(inner, None, sweep) or "none"
        tol = over("the SMC gains", inner)
        return Claim(cid, "5.2", quote, claimed, measured, why, None, by_setting, tol)

    onset, end = figure_text(facts.onset_s, "s"), figure_text(facts.duration_s, "s")
    loss = f"{percent_text(facts.max_loss)} loss"
    return [
        claim(
            "vs-smc-overshoot-settling",
            "with respect to the position and attitude tracking process of the system, the "
            "overshoot and adjustment time of the proposed method are small",
            "smaller than SMC",
            {"overshoot": "overshoot_pct", "settling before onset": "settling_time_s"},
            lambda d: (
                f"default SMC gains, overshoot [%] NFTSMC vs SMC: "
                f"{text(d['overshoot'], '%')}. 2 % settling before {onset} [s]: "
                f"{text(d['settling before onset'], 's')}"
            ),
            "The paper gives no SMC gains. Overshoot and 2 % settling time (before the fault) "
            "of the NFTSMC must be no larger than the SMC's on x, y, z, pitch, at the default "
            "SMC gains (both experiments) and at each swept setting (experiment 1); 'depends' "
            "when that holds at some settings and not at others. The default slope was chosen "
            "so that the SMC settles like the NFTSMC from experiment 1's errors. Both "
            "controllers' overshoot is a small fraction of a percent.",
        ),
        claim(
            "vs-smc-chattering",
            "the proposed method is able to effectively suppress the chattering of the system, "
            "while the traditional sliding mode control cannot",
            "less chattering than SMC",
            {"chattering": "chattering_hf_rms"},
            lambda d: (
                f"default SMC gains, high-frequency RMS of the input (above 20 Hz) NFTSMC "
                f"vs SMC: {text(d, '')}"
            ),
            "The NFTSMC's input chattering must be no larger than the SMC's on every channel, "
            "at every SMC setting tried. The SMC's sign() term switches at the sample rate; "
            "the improved reaching law and the observer's compensation leave the NFTSMC's "
            "input smooth.",
        ),
        claim(
            "vs-smc-fault-recovery",
            "when the actuator faults and internal and external disturbances occur "
            "simultaneously, the method proposed in this paper is able to quickly stabilize the "
            "system, while the traditional sliding mode causes severe system jitter, and the "
            "adjustment time is large",
            "faster, smaller deviation than SMC",
            {"recovery": "recovery_time_s", "peak deviation": "peak_deviation_after_onset"},
            lambda d: (
                f"default SMC gains, recovery to 1 mm / 1 mrad after {onset} NFTSMC vs "
                f"SMC: {text(d['recovery'], 's')}. Peak deviation after {onset}: "
                f"{text(d['peak deviation'], '')}"
            ),
            "Recovery time and peak deviation after the fault of the NFTSMC must be no larger "
            "than the SMC's on every channel, at each SMC setting. The SMC baseline has no "
            f"observer (as the paper's comparison implies), so its offset after the {loss} is "
            "set by its switching gain eps_sw, which the paper never gives: the default 0.1 "
            "was sized for a run with an observer, and a gain large enough to cover the fault "
            "removes the offset. The NFTSMC's observer cancels the loss. 'never' means the "
            f"error did not return within the band before {end}.",
        ),
    ]
