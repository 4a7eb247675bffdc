"""The fidelity study in words: its table, its conclusion and the controller-variants section.

Read from ``fidelity.json`` (the ``document`` of :func:`aero_pin.analysis.fidelity.write_fidelity`)
and, for the conclusion's last sentence, ``coupling.json``. A run that was lost (diverged, or
stopped before the end) is named as lost, with its time and reason, in every cell and clause
where it appears; none of its metrics is quoted as a performance (:mod:`.lost`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from aero_pin.analysis.describe import arm_text, fault_text, lumped_text, motion_text, noise_text
from aero_pin.analysis.lost import is_lost, lost_cell, lost_text, outcome_cell
from aero_pin.sim.spec import run_label

HOLD_M = 0.01
"""A vehicle "holds position" when its worst final position error is below this [m]."""

PAIRS = (("nftsmc", "fto", "NFTSMC + FTO"), ("smc", "none", "the SMC baseline"))
"""The (controller, observer) pairs the conclusion compares, with their names in prose."""

POSITION = ("x", "y", "z")
VEHICLE = "vehicle"


def _f(x, unit: str, scale: float = 1.0, digits: int = 3) -> str:
    return "never" if x is None else f"{x * scale:.{digits}g} {unit}"


def _mm(x: float | None) -> str:
    """A length [m] in mm, or in m from 10 m on."""
    if x is None or not math.isfinite(x):
        return "never"
    return f"{x:.3g} m" if x >= 10.0 else f"{x * 1e3:.3g} mm"


def _worst_final(metrics: Mapping) -> float:
    """The largest final position error of one run [m] (inf when one is missing)."""
    channels = metrics["channels"]
    return max(channels[c]["final_error"] or math.inf for c in POSITION)


def _final_errors(runs: dict, scenarios: list[str], label: str, plant: str) -> dict:
    """Per position channel, the largest final error over the experiments [m]."""
    return {
        c: max(
            runs[f"{s}/{label}"]["plants"][plant]["channels"][c]["final_error"] or math.inf
            for s in scenarios
        )
        for c in POSITION
    }


def _agreement(truth: float, model: float) -> str:
    ratio = truth / max(model, 1e-12)
    if ratio > 3:
        return f"{ratio:.0f}x too optimistic"
    if ratio < 1 / 3:
        return f"{1 / ratio:.0f}x too pessimistic"
    return "close to the truth"


def _ending(metrics: dict, lumped: Mapping) -> str:
    """How a run ends on x, y, z: an oscillation (amplitude, frequency, growing or not) when
    the last seconds swing by more than ``HOLD_M``, else its worst final error; with what the
    rigid-lumped run (``lumped``, its metrics) predicts."""
    predicted = (
        f"the rigid-lumped plant is {lost_text(lumped)}"
        if is_lost(lumped)
        else f"rigid-lumped predicts a final error of {_mm(_worst_final(lumped))}"
    )
    channels = metrics["channels"]
    swings = {c: channels[c].get("oscillation") or {} for c in POSITION}
    worst = max(swings, key=lambda c: swings[c].get("amplitude") or 0.0)
    swing = swings[worst]
    if (swing.get("amplitude") or 0.0) > HOLD_M:
        growth = "growing" if swing["growing"] else "not growing"
        return (
            f"it ends in an oscillation on {worst} of amplitude {_mm(swing['amplitude'])} at "
            f"{_f(swing['frequency_hz'], 'Hz')} ({growth}; {predicted})"
        )
    return f"worst final position error {_mm(_worst_final(metrics))} ({predicted})"


def _when(truth_runs: list[Mapping]) -> str:
    """Which part of the runs their final errors describe."""
    if truth_runs and all(m.get("onset_s", 0.0) is None for m in truth_runs):
        return "at the end of the run (it ends before any fault or arm motion)"
    return "after the fault and the arm motion"


def _pair_clause(runs: dict, scenarios: list[str], label: str, name: str) -> str:
    """What one (controller, observer) pair does on the multibody plant over the scenarios,
    and what the rigid-lumped plant predicts: lost runs named, finite errors of the rest."""
    truth = {s: runs[f"{s}/{label}"]["plants"]["multibody"] for s in scenarios}
    lumped = {s: runs[f"{s}/{label}"]["plants"]["rigid-lumped"] for s in scenarios}
    lost = [s for s in scenarios if is_lost(truth[s])]
    kept = [s for s in scenarios if s not in lost]
    clauses = []
    if lost:
        where = "; ".join(f"in {s} {lost_text(truth[s])}" for s in lost)
        predicted = [s for s in lost if is_lost(lumped[s])]
        if len(predicted) == len(lost):
            lumped_says = "the rigid-lumped plant loses it too"
        elif not predicted:
            lumped_says = "which the rigid-lumped plant does not predict (it flies to the end)"
        else:
            lumped_says = f"the rigid-lumped plant loses it only in {', '.join(predicted)}"
        clauses.append(f"On the multibody plant, {name} is **lost** {where}; {lumped_says}")
    if kept:
        lumped_lost = [s for s in kept if is_lost(lumped[s])]
        compared = [s for s in kept if s not in lumped_lost]
        truth_err = _final_errors(runs, kept, label, "multibody")
        worst = max(truth_err, key=truth_err.get)
        holds = "holds" if truth_err[worst] < HOLD_M else "does not hold"
        subject = "Elsewhere it" if lost else f"On the multibody plant, {name}"
        where = f" in {', '.join(kept)}" if lost else ""
        clause = (
            f"{subject} {holds} position within {HOLD_M * 100:.0f} cm{where} "
            f"{_when([truth[s] for s in kept])} (worst final error {_mm(truth_err[worst])}, "
            f"on {worst})"
        )
        if compared:
            model = _final_errors(runs, compared, label, "rigid-lumped")
            mine = _final_errors(runs, compared, label, "multibody")
            optimistic = max(mine, key=lambda c: mine[c] / max(model[c], 1e-12))
            clause += (
                f"; the rigid-lumped plant predicts {_mm(model[worst])} there, "
                f"{_agreement(mine[worst], model[worst])}"
            )
            if optimistic != worst:
                clause += (
                    f", and {_mm(model[optimistic])} on {optimistic} against "
                    f"{_mm(mine[optimistic])}, {_agreement(mine[optimistic], model[optimistic])}"
                )
        for s in lumped_lost:
            clause += (
                f"; in {s} the rigid-lumped plant is {lost_text(lumped[s])} where the truth "
                "flies, too pessimistic"
            )
        clauses.append(clause)
    return ". ".join(clauses) + "."


def _printed_law_sentence(runs: dict) -> str | None:
    """The printed law (27) on the multibody plant, against the standard form."""
    printed_key = next(
        (k for k in runs if k.endswith("/" + run_label("nftsmc-printed", "fto"))), None
    )
    if printed_key is None:
        return None
    scenario = printed_key.split("/")[0]
    truth = runs[printed_key]["plants"]["multibody"]
    standard = runs[f"{scenario}/{run_label('nftsmc', 'fto')}"]["plants"]["multibody"]
    lumped = runs[printed_key]["plants"]["rigid-lumped"]
    head = "The printed law (27), with its floor on |e_dot|,"
    standard_text = (
        f"the standard form is {lost_text(standard)}"
        if is_lost(standard)
        else "the standard form flies to the end"
    )
    if is_lost(truth):
        return (
            f"{head} is **lost** on the multibody plant in {scenario}: {lost_text(truth)}; "
            f"{standard_text}."
        )
    errors = [
        max(
            truth["channels"][c]["final_error"] or math.inf,
            (truth["channels"][c].get("oscillation") or {}).get("amplitude") or 0.0,
        )
        for c in POSITION
    ]
    holds = "holds" if max(errors) < HOLD_M else "does not hold"
    onset = truth["onset_s"]
    pitch = truth["channels"]["theta"]["peak_deviation_after_onset"]
    sentence = (
        f"{head} {holds} position on the multibody plant in {scenario}: {_ending(truth, lumped)}"
    )
    if onset is not None and pitch is not None:
        sentence += f", pitch peak after the onset ({_f(onset, 's')}) {_f(pitch, 'mrad', 1e3)}"
        if is_lost(standard):
            sentence += f" ({standard_text})"
        else:
            pitch_std = standard["channels"]["theta"]["peak_deviation_after_onset"]
            sentence += f" against {_f(pitch_std, 'mrad', 1e3)} for the standard form"
    return sentence + "."


def _vehicle_clause(runs: dict, scenarios: list[str], label: str, name: str, preset: str) -> str:
    """What one pair does on the vehicle rung (preset ``preset``) against the multibody plant:
    lost runs named, else the worst final position error of each."""
    if not all(VEHICLE in runs[f"{s}/{label}"]["plants"] for s in scenarios):
        return ""
    on = {s: runs[f"{s}/{label}"]["plants"][VEHICLE] for s in scenarios}
    lost = [s for s in scenarios if is_lost(on[s])]
    head = f"On the vehicle rung (preset `{preset}`), {name}"
    if lost:
        where = "; ".join(f"in {s} {lost_text(on[s])}" for s in lost)
        return f"{head} is **lost** {where}."
    vehicle = _final_errors(runs, scenarios, label, VEHICLE)
    worst = max(vehicle, key=vehicle.get)
    truth = _final_errors(runs, scenarios, label, "multibody")
    holds = "holds" if vehicle[worst] < HOLD_M else "does not hold"
    return (
        f"{head} {holds} position within {HOLD_M * 100:.0f} cm (worst final error "
        f"{_mm(vehicle[worst])} on {worst}, {_mm(truth[worst])} on the multibody plant)."
    )


def pair_clauses(document: dict) -> list[str]:
    """Per pair of :data:`PAIRS`, what it does on the multibody plant over the scenarios and
    what the rigid-lumped plant predicts (lost runs named)."""
    runs, scenarios = document["runs"], list(document["scenarios"])
    preset = (document.get("vehicle_preset") or {}).get("name", "")
    clauses = []
    for controller, observer, name in PAIRS:
        label = run_label(controller, observer)
        clauses.append(_pair_clause(runs, scenarios, label, name))
        on_vehicle = _vehicle_clause(runs, scenarios, label, name, preset)
        if on_vehicle:
            clauses.append(on_vehicle)
    return clauses


def fidelity_conclusion(document: dict, coupling: dict | None = None) -> str:
    """Plain-language conclusion, every clause decided by the numbers of ``fidelity.json``
    (``document``) and ``coupling.json`` (``coupling``; its sentence left out when None)."""
    runs = document["runs"]
    sentences = pair_clauses(document)
    printed = _printed_law_sentence(runs)
    if printed is not None:
        sentences.append(printed)
    if coupling is not None:
        term = coupling["lumped_term"]
        sentences.append(
            "The difference is what the coupling study measures: the arm's pitch moment on the "
            f"airframe changes by {coupling['headline']['exact_pitch_moment_range_n_m']:.2f} "
            "N m over the motion and is present before and after it, while the lumped term is a "
            f"{term['end_s'] - term['start_s']:g} s transient of at most {term['amplitude']:g}. "
            "An observer estimates that moment and the controller cancels it; a controller "
            "without one is left with the tilt it causes, which the lumped model does not show."
        )
    return " ".join(sentences)


FIDELITY_HEADER = (
    "| run | plant | outcome | x settling (2 %) | x peak after onset | z peak after onset "
    "| pitch peak after onset | x final error | observer RMS error, pitch, after onset "
    "| rotor samples at a limit |\n|---|---|---|---|---|---|---|---|---|---|"
)


def _value(channel: Mapping, key: str, text) -> str:
    """A channel metric's cell: ``text(value)``, or "n/a" when the metric does not apply."""
    value = channel.get(key)
    if value is None and key in (channel.get("not_applicable") or {}):
        return "n/a"
    return text(value)


def fidelity_row(key: str, plant: str, m: Mapping) -> str:
    """One table row: a run on one plant (every metric cell says "lost" for a lost run)."""
    if is_lost(m):
        return f"| {key} | {plant} | {outcome_cell(m)} |" + f" {lost_cell(m)} |" * 7
    ch = m["channels"]
    est = m["estimation_vs_true_gamma"]
    est_text = "no observer" if est is None else f"{est['theta']['rms_error_after_onset']:.3g}"
    cells = [
        _value(ch["x"], "settling_time_s", lambda v: _f(v, "s")),
        _value(ch["x"], "peak_deviation_after_onset", _mm),
        _value(ch["z"], "peak_deviation_after_onset", _mm),
        _value(ch["theta"], "peak_deviation_after_onset", lambda v: _f(v, "mrad", 1e3)),
        _value(ch["x"], "final_error", _mm),
        est_text,
        f"{100 * m['rotors'].get('fraction_of_samples_saturated', 0.0):.2g} %",
    ]
    return f"| {key} | {plant} | complete | " + " | ".join(cells) + " |"


def fidelity_table(runs: Mapping) -> str:
    """The fidelity table: one row per run and plant."""
    rows = [
        fidelity_row(key, plant, m)
        for key, run in runs.items()
        for plant, m in run["plants"].items()
    ]
    return FIDELITY_HEADER + "\n" + "\n".join(rows)


def scenario_lines(document: dict) -> str:
    """The scenarios of the study, one line each, as the runs read them."""
    return "\n".join(
        f"- `{name}`: {motion_text(doc)}; {fault_text(doc)}; arm {arm_text(doc)}; "
        f"{lumped_text(doc)} on the lumped plants; {noise_text(doc)}; {doc['duration_s']:g} s "
        f"at {doc['control_rate_hz']:g} Hz."
        for name, doc in document["scenarios"].items()
    )


def fidelity_headline(runs: Mapping) -> dict:
    """Per run: the multibody outcome and the headline numbers (None for a lost run's)."""
    headline = {}
    for key, run in runs.items():
        truth, lumped = run["plants"]["multibody"], run["plants"]["rigid-lumped"]
        gap = run["gaps"]["rigid-lumped_minus_multibody"]
        either = is_lost(truth) or is_lost(lumped)
        headline[key] = {
            "multibody_outcome": outcome_cell(truth).strip("*"),
            "rigid_lumped_outcome": outcome_cell(lumped).strip("*"),
            "x_peak_after_onset_gap_m": None if either else gap["x"]["peak_deviation_after_onset"],
            "x_final_error_gap_m": None if either else gap["x"]["final_error"],
            "theta_peak_after_onset_gap_rad": None
            if either
            else gap["theta"]["peak_deviation_after_onset"],
            "multibody_x_final_error_m": None
            if is_lost(truth)
            else truth["channels"]["x"]["final_error"],
            "lumped_x_final_error_m": None
            if is_lost(lumped)
            else lumped["channels"]["x"]["final_error"],
        }
    return headline


VARIANTS_HEADER = (
    "| controller | variant | outcome | peak position error | RMS position error "
    "| peak attitude error | smallest rotor margin | observer's pitch estimate, RMS [rad/s^2] |\n"
    "|---|---|---|---|---|---|---|---|"
)


def variants_table(variants: Mapping) -> str:
    """The controller variants' table (every metric cell says "lost" for a lost run)."""
    rows = []
    for controller, by_variant in variants.items():
        for name, m in by_variant.items():
            if is_lost(m):
                lost = f" {lost_cell(m)} |" * 5
                rows.append(f"| {controller} | {name} | {outcome_cell(m)} |{lost}")
                continue
            rows.append(
                f"| {controller} | {name} | complete | {_mm(m['position_error_peak_m'])} | "
                f"{_mm(m['position_error_rms_m'])} | "
                f"{_f(m['attitude_error_peak_rad'], 'mrad', 1e3)} | "
                f"{_f(m['rotor_margin_min_n'], 'N')} | "
                f"{m['observer_pitch_estimate_rms_rad_s2']:.3g} |"
            )
    return VARIANTS_HEADER + "\n" + "\n".join(rows)


FIDELITY_INTRO = """Five plants: `paper` ({paper_plant}), `rigid-lumped` (one rigid body with the
robot's total mass and airframe inertia, its rotor thrusts with their limits, the lumped
d_tau), `rigid-exact` (the airframe with the exact arm wrench of the scripted motion on all
six axes), `multibody` (Pinocchio: the free-flying airframe and the arm joints, rotor forces
at the rotor frames, the arm joints driven by computed torque along the cycloid), `vehicle`
(the multibody plant with the effects of preset {preset}). On the
four rotorcraft plants the controller runs as a cascade (position control -> thrust and
attitude references through a filter -> attitude control -> allocation); their attitude
metrics are measured against the commanded attitude. A run that diverged is **lost** from the
time it left the envelope; its row says when and why, and none of its numbers is quoted.
Every number is in `{folder}fidelity.json`, with the fidelity gap (rigid-lumped minus
multibody, paper minus multibody, vehicle minus multibody) for each metric."""


def fidelity_body(
    document: dict, coupling: dict | None, folder: str = "", replays: str = ""
) -> str:
    """The fidelity study's text without its heading: scenarios, plants, the conclusion, the
    table, ``replays`` (Markdown, before the figures) and the figures (their paths prefixed
    with ``folder``, e.g. ``"fidelity/"``)."""
    figures = "\n".join(f"![{n}]({folder}{n})" for n in document["figures"])
    preset = document.get("vehicle_preset") or {"name": "none", "description": "none"}
    intro = FIDELITY_INTRO.format(
        paper_plant=document["paper_plant"],
        folder=folder,
        preset=f"`{preset['name']}`: {preset['description']}",
    )
    robot = f"**{document['robot']}** ({document['robot_origin']})"
    allocation = document.get("allocation", "pinv")
    allocated = (
        "the paper's least-norm allocation"
        if allocation == "pinv"
        else f"the `{allocation}` allocation on the rotorcraft plants"
    )
    return f"""Robot: {robot}; {allocated}. The scenarios, as the runs read them:

{scenario_lines(document)}

{intro}

**Conclusion.** {fidelity_conclusion(document, coupling)}

{fidelity_table(document["runs"])}

{replays}{figures}
"""


def fidelity_section(fidelity: dict, pages: list[str], coupling: dict) -> tuple[str, dict]:
    """The main report's fidelity section and its headline numbers."""
    document = fidelity["document"]
    links = "\n".join(f"- [{p}]({p})" for p in pages)
    replays = (
        f"Meshcat replays (open in a browser; multibody solid, rigid-lumped ghost):\n\n{links}\n\n"
        if pages
        else ""
    )
    text = (
        "## 3. Model fidelity: the same controller on plants of rising fidelity\n\n"
        + fidelity_body(document, coupling, "fidelity/", replays)
    )
    return text, fidelity_headline(document["runs"])


def variants_body(variants: Mapping, folder: str = "") -> str:
    """The controller-variants text without its heading (``fidelity/controller_variants.json``)."""
    scenario = variants["scenario"]
    return f"""Scenario `{scenario["name"]}`: {scenario["description"]}; arm {arm_text(scenario)};
{noise_text(scenario)}; {scenario["duration_s"]:g} s. The exact feed-forward adds the arm
reaction Pinocchio predicts for the planned motion (RNEA at the measured attitude and rates,
all six axes); the lumped one adds the paper's d_tau; with both an observer and a
feed-forward the observer is told the feed-forward, so it estimates only the residual.
Errors after the arm starts; attitude against the commanded attitude.

**Conclusion.** {variants["conclusion"]}

{variants_table(variants["variants"])}

![controller variants]({folder}{variants["figure"]})
"""


def variants_section(document: dict) -> str:
    """The main report's section on observer against feed-forward."""
    return (
        "## 4. Observer or feed-forward? The controller question on the multibody plant\n\n"
        + variants_body(document["controller_variants"], "fidelity/")
    )
