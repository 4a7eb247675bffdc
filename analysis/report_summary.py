"""The main report's one-page summary: each finding in a sentence or two, with its figure.

Read from ``summary.json``'s document (every headline number of the studies); the details
follow in the report's numbered sections. A run that was lost is named as lost here too.
"""

from __future__ import annotations

from collections.abc import Mapping

from aero_pin.analysis.sweep_coarse import COARSE_SWEEPS, worst_single

THUMB = '<img src="{src}" alt="{alt}" width="420">'
"""A figure shrunk to fit two a row (Markdown viewers render inline HTML images)."""


def _coupling(summary: Mapping) -> tuple[str, str]:
    h = summary["coupling"]
    text = (
        f"**The arm's coupling** (section 1). Along the paper's arm motion the exact pitch "
        f"moment on the airframe changes by {h['exact_pitch_moment_range_n_m']:.3f} N m; the "
        f"paper's lumped term peaks at {h['lumped_peak_torque_reading_n_m']:.3g} N m read as a "
        f"torque ({h['exact_range_over_lumped_peak_torque_reading']:.1f}x smaller) and at "
        f"{h['lumped_peak_paper_reading_n_m']:.3g} N m read as an angular acceleration "
        f"({h['exact_range_over_lumped_peak_paper_reading']:.0f}x smaller)."
    )
    return text, "coupling/coupling.png"


def _paper(summary: Mapping, figures: list[str]) -> tuple[str, str | None]:
    c = summary["paper_claims"]
    text = (
        f"**The paper on its own model** (section 2). Of its {c['total']} quantitative claims "
        f"{c['reproduced']} reproduce, {c['not_reproduced']} do not and "
        f"{c['depends_on_unstated_choice']} depend on a choice the paper does not state."
    )
    shown = next((f for f in figures if "exp1" in f), figures[0] if figures else None)
    return text, None if shown is None else f"paper/{shown}"


def _fidelity(summary: Mapping) -> tuple[str, str | None]:
    runs = summary["fidelity"]
    outcomes = {k: v["multibody_outcome"] for k, v in runs.items()}
    lost = {k: why for k, why in outcomes.items() if why != "complete"}
    flew = {k: v for k, v in runs.items() if k not in lost}
    parts = [f"{len(flew)} of {len(runs)} runs fly to the end on the multibody plant"]
    if lost:
        parts.append("**lost**: " + "; ".join(f"{k} {why}" for k, why in lost.items()))
    text = "**Model fidelity** (section 3). " + "; ".join(parts) + "."
    text += "".join(f" {clause}" for clause in summary.get("fidelity_findings", []))
    key = next(iter(runs), None)
    figure = None
    if key is not None:
        scenario, pair = key.split("/")
        figure = f"fidelity/{scenario}_{pair.split(' + ')[0]}_channels.png"
    return text, figure


def _variants(summary: Mapping) -> tuple[str, str] | None:
    conclusion = summary.get("controller_variants_conclusion")
    if not conclusion:
        return None
    return (
        f"**Observer or feed-forward** (section 4). {conclusion}",
        "fidelity/controller_variants.png",
    )


def _sweeps(summary: Mapping) -> tuple[str, str] | None:
    sweeps = summary.get("sweeps")
    if not sweeps or COARSE_SWEEPS[1] not in sweeps:
        return None
    envelope = sweeps[COARSE_SWEEPS[1]]
    words = []
    for pair, by_onset in envelope["pairs"].items():
        for onset, entry in by_onset.items():
            worst = worst_single(entry)
            survived = (
                "no single-rotor loss (not even the smallest swept)"
                if worst is None
                else "no single-rotor loss (only the healthy rotors)"
                if worst == 0.0
                else f"every single-rotor loss up to {100 * worst:.0f} %"
            )
            words.append(f"{pair} (onset {onset} s) survives {survived}")
    text = "**Rotor loss** (section 5, coarse fault envelope): " + "; ".join(words) + "."
    return text, f"sweeps/{COARSE_SWEEPS[1]}/fault_envelope_polar.png"


def summary_section(summary: Mapping, paper_figures: list[str]) -> str:
    """The one-page summary: the findings, each with its figure (paths relative to the
    report), from ``summary.json``'s document and the paper study's figure names."""
    findings = [_coupling(summary), _paper(summary, paper_figures), _fidelity(summary)]
    findings += [f for f in (_variants(summary), _sweeps(summary)) if f is not None]
    lines = []
    for text, figure in findings:
        lines.append(f"- {text}")
        if figure is not None:
            lines.append(f"\n  {THUMB.format(src=figure, alt=figure.rsplit('/', 1)[-1])}\n")
    return "## Summary\n\n" + "\n".join(lines) + "\n\nThe details follow, section by section.\n"
