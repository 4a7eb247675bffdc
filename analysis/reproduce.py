"""``aero-pin reproduce``: the main job. Runs every study and writes one report.

It runs the coupling study (the arm's exact wrench against the paper's lumped term), the
paper reproduction (Figures 2-11 and the claims audit on the paper's own plant) and the
fidelity study (the same controller on the rigid and multibody plants), and writes meshcat
pages per paper scenario and controller (multibody truth against the rigid-lumped ghost).
Writes ``DIR/report.md`` (figures embedded, numbers quoted) and ``DIR/summary.json`` (every
headline number), each atomically.

``--robot`` / ``--urdf`` choose the robot of every study that uses one (the coupling study,
the rotorcraft plants of the fidelity study, the pages); the paper reproduction runs the
paper's own six-channel model with its Table 1 vehicle whatever the robot, and the report
says so. A robot a study cannot use is refused before anything runs. Every number and
scenario fact in the prose is read from the JSON the studies write (``coupling.json``,
``paper/claims.json``, ``fidelity.json``), never from literals.
"""

from __future__ import annotations

import argparse
import math
from concurrent.futures import ThreadPoolExecutor
from contextlib import ExitStack, contextmanager
from pathlib import Path

from aero_pin import __version__
from aero_pin.analysis.claims_markdown import claims_markdown
from aero_pin.analysis.claims_rules import DEPENDS
from aero_pin.analysis.coupling_report import write_coupling
from aero_pin.analysis.describe import arm_text, fault_text, lumped_text, noise_text
from aero_pin.analysis.fidelity import SCENARIOS as FIDELITY_SCENARIOS
from aero_pin.analysis.fidelity import fidelity_specs, study_key, write_fidelity
from aero_pin.analysis.paper_report import write_paper
from aero_pin.analysis.progress import Progress
from aero_pin.analysis.sweep_coarse import coarse_sweeps_section, run_coarse_sweeps
from aero_pin.cli import Command
from aero_pin.io import atomic_write_json, atomic_write_text
from aero_pin.robot.options import add_robot_arguments, robot_from_args
from aero_pin.scenarios import load_scenario
from aero_pin.sim.loop import check_scenario_memory
from aero_pin.sim.parallel import submit_specs
from aero_pin.sim.spec import run_label
from aero_pin.studies import require_arm_motion_fits, require_flyable
from aero_pin.sweep.runner import local_client
from aero_pin.viewer.page import write_compare_page


def coupling_section(summary: dict) -> str:
    """The report's coupling section, drawn from ``coupling.json``'s numbers."""
    h = summary["headline"]
    fixed = summary["fixed_airframe"]
    free = summary["free_airframe_g0"]
    split = fixed["pitch_moment_split"]
    axes = fixed["axes"]
    rows = "\n".join(
        f"| {axis} | {a['exact_peak']:.4g} | {a['exact_rms']:.4g} | {a['unmodelled_rms']:.4g} | "
        f"{a['lumped_rms_error_torque_reading']:.4g} | {a['lumped_rms_error_paper_reading']:.4g} |"
        for axis, a in axes.items()
    )
    header = (
        "| axis | exact peak | exact RMS | unmodelled RMS | lumped RMS error (torque reading) "
        "| lumped RMS error (paper reading) |\n|---|---|---|---|---|---|"
    )
    ratio_torque = h["exact_range_over_lumped_peak_torque_reading"]
    ratio_paper = h["exact_range_over_lumped_peak_paper_reading"]
    com = summary["system_com_body_m"]
    inertia = summary["system_inertia_diag_kg_m2"]
    missed = [axis for axis, a in axes.items() if axis != "ty" and a["unmodelled_peak"] > 1e-6]
    term, motion = summary["lumped_term"], summary["motion"]
    amplitude, t_on, t_off = term["amplitude"], term["start_s"], term["end_s"]
    q0 = ", ".join(f"{math.degrees(q):.0f}" for q in motion["q0_rad"])
    qf = ", ".join(f"{math.degrees(q):.0f}" for q in motion["qf_rad"])
    m_start, m_end = motion["start_s"], motion["start_s"] + motion["duration_s"]
    static, inertial = split["static"]["range_n_m"], split["inertial"]["peak_n_m"]
    nature = (
        "almost all static: the arm's weight acting through a moving centre of mass"
        if static > 3 * inertial
        else "largely inertial: the arm's accelerations matter as much as its weight"
    )
    paper_iyy = summary["paper_vehicle"]["inertia_kg_m2"][1]
    return f"""## 1. The lumped arm term against the exact coupling

Robot: **{summary["robot"]}** ({summary["robot_origin"]}); arm mass {summary["arm_mass_kg"]:.3g} kg.
The paper replaces the arm's whole effect by one pitch term, d_tau = {amplitude:g} cos(pi t / 3)
on t in [{t_on:g}, {t_off:g}] s (eq. 40; the values of scenario `{summary["scenario"]}`).
Pinocchio's RNEA gives the exact wrench the arm exerts on the airframe along the same scripted
motion (cycloid from [{q0}] deg to [{qf}] deg, {m_start:g} s to {m_end:g} s), body frame, about
the airframe CoM. Window {summary["window_s"][0]:g} s to {summary["window_s"][1]:g} s,
{summary["samples"]} samples.

**Headline.** With the airframe held level, the exact pitch moment changes by
**{h["exact_pitch_moment_range_n_m"]:.3f} N m** over the motion (from
{split["total"]["start_n_m"]:+.3f} to {split["total"]["end_n_m"]:+.3f} N m), against the
lumped term's peak of {h["lumped_peak_torque_reading_n_m"]:.3g} (read as a torque,
{ratio_torque:.1f}x smaller) or {amplitude:g} rad/s^2 x Iyy ({summary["iyy_kg_m2"]:.3g} kg m^2) =
{h["lumped_peak_paper_reading_n_m"]:.4f} N m (the paper's reading as an angular acceleration,
{ratio_paper:.1f}x smaller).
The exact moment is {nature} (static part range {static:.3f} N m, inertial part peak
{inertial:.4f} N m). It is also present before t = {t_on:g} s and after t = {t_off:g} s, when
the lumped term is zero. The lumped model has no term at all on
{", ".join(missed) or "no other axis"}, where the exact reaction is non-zero.

![coupling](coupling/coupling.png)

Airframe fixed, gravity on (N, N m). "Unmodelled" is the exact wrench minus what the paper's
rigid m_T body already contains (the arm's mass as a point at the CoM).

{header}
{rows}

Airframe free-floating (g = 0, no thrust, so that the airframe's own motion shows without a
stabilising loop): it moves {free["airframe_displacement_m"] * 1000:.1f} mm and pitches
{free["airframe_peak_pitch_rad"] * 1000:.1f} mrad in reaction; total momentum is conserved to
{max(free["momentum_drift_max"]):.1e}.

The system CoM moves from x = {com["start"][0] * 1000:+.1f} mm to {com["end"][0] * 1000:+.1f} mm
(body frame; z {com["start"][2] * 1000:+.1f} to {com["end"][2] * 1000:+.1f} mm). The total inertia
about the system CoM: Iyy {inertia["min"][1]:.4f} to {inertia["max"][1]:.4f} kg m^2 (the paper's
model uses {paper_iyy:g} throughout).
"""


def paper_section(paper: dict) -> str:
    """The report's paper-reproduction section: the claims table and the figures."""
    c = paper["summary"]["claims"]
    figures = "\n".join(f"![{name}](paper/{name})" for name in paper["summary"]["figures"])
    table = claims_markdown(paper["claims"]).split("\n", 2)[2]
    depends = [claim.id for claim in paper["claims"] if claim.verdict == DEPENDS]
    which = f" (`{'`, `'.join(depends)}`; each names the choice it rests on)" if depends else ""
    return f"""## 2. The paper on its own plant: reproduction and claims audit

The paper's model (eqs. 4-6 with the corrections listed in the README) with the paper's own
vehicle (Table 1, whatever robot the other studies fly), its faults, finite-time observer and
NFTSMC with the improved reaching law (Table 2 gains), against a conventional SMC.
Of {c["total"]} quantitative claims, **{c["reproduced"]} reproduce**, **{c["not_reproduced"]} do
not**, and **{c["depends_on_unstated_choice"]} depend on a choice the paper does not
state**{which}. Every verdict is computed from the measured figure and the tolerance its rule
states. Details: `paper/claims.md`, `paper/claims.json`; every run's metrics:
`paper/paper.json`.

{table}
{figures}
"""


def _f(x, unit: str, scale: float = 1.0, digits: int = 3) -> str:
    return "never" if x is None else f"{x * scale:.{digits}g} {unit}"


def _mm(x: float | None) -> str:
    """A length [m] in mm, or in m from 10 m on."""
    if x is None or not math.isfinite(x):
        return "never"
    return f"{x:.3g} m" if x >= 10.0 else f"{x * 1e3:.3g} mm"


HOLD_M = 0.01
"""A vehicle "holds position" when its worst final position error is below this [m]."""

PAIRS = (("nftsmc", "fto", "NFTSMC + FTO"), ("smc", "none", "the SMC baseline"))
"""The (controller, observer) pairs the conclusion compares, with their names in prose."""


def _final_errors(runs: dict, scenarios: list[str], label: str, plant: str) -> dict:
    """Per position channel, the largest final error over the experiments [m]."""
    return {
        c: max(
            runs[f"{s}/{label}"]["plants"][plant]["channels"][c]["final_error"] or math.inf
            for s in scenarios
        )
        for c in ("x", "y", "z")
    }


def _ending(metrics: dict, lumped_worst: float) -> str:
    """How a run ends on x, y, z: an oscillation (amplitude, frequency, growing or not) when
    the last seconds swing by more than ``HOLD_M``, else its worst final error."""
    channels = metrics["channels"]
    swings = {c: channels[c].get("oscillation") or {} for c in ("x", "y", "z")}
    worst = max(swings, key=lambda c: swings[c].get("amplitude") or 0.0)
    swing = swings[worst]
    if (swing.get("amplitude") or 0.0) > HOLD_M:
        growth = "growing" if swing["growing"] else "not growing"
        return (
            f"it ends in an oscillation on {worst} of amplitude {_mm(swing['amplitude'])} at "
            f"{_f(swing['frequency_hz'], 'Hz')} ({growth}; rigid-lumped predicts a final error "
            f"of {_mm(lumped_worst)})"
        )
    worst_final = max(channels[c]["final_error"] or math.inf for c in ("x", "y", "z"))
    return (
        f"worst final position error {_mm(worst_final)} (rigid-lumped predicts {_mm(lumped_worst)})"
    )


def _agreement(truth: float, model: float) -> str:
    ratio = truth / max(model, 1e-12)
    if ratio > 3:
        return f"{ratio:.0f}x too optimistic"
    if ratio < 1 / 3:
        return f"{1 / ratio:.0f}x too pessimistic"
    return "close to the truth"


def fidelity_conclusion(document: dict, coupling: dict) -> str:
    """Plain-language conclusion, every clause decided by the numbers of ``fidelity.json``
    (``document``) and ``coupling.json`` (``coupling``)."""
    runs, scenarios = document["runs"], list(document["scenarios"])
    sentences = []
    for controller, observer, name in PAIRS:
        label = run_label(controller, observer)
        truth = _final_errors(runs, scenarios, label, "multibody")
        lumped = _final_errors(runs, scenarios, label, "rigid-lumped")
        worst = max(truth, key=truth.get)
        optimistic = max(truth, key=lambda c: truth[c] / max(lumped[c], 1e-12))
        holds = "holds" if truth[worst] < HOLD_M else "does not hold"
        clause = (
            f"On the multibody plant, {name} {holds} position within {HOLD_M * 100:.0f} cm "
            f"after the fault and the arm motion (worst final error "
            f"{_mm(truth[worst])}, on {worst}); the rigid-lumped plant predicts "
            f"{_mm(lumped[worst])} there, {_agreement(truth[worst], lumped[worst])}"
        )
        if optimistic != worst:
            clause += (
                f", and {_mm(lumped[optimistic])} on {optimistic} against "
                f"{_mm(truth[optimistic])}, "
                f"{_agreement(truth[optimistic], lumped[optimistic])}"
            )
        sentences.append(clause + ".")
    printed_key = next(
        (k for k in runs if k.endswith("/" + run_label("nftsmc-printed", "fto"))), None
    )
    if printed_key is not None:
        scenario = printed_key.split("/")[0]
        truth = runs[printed_key]["plants"]["multibody"]
        standard = runs[f"{scenario}/{run_label('nftsmc', 'fto')}"]["plants"]["multibody"]
        errors = [truth["channels"][c]["final_error"] or math.inf for c in ("x", "y", "z")]
        errors = [
            max(e, (truth["channels"][c].get("oscillation") or {}).get("amplitude") or 0.0)
            for e, c in zip(errors, ("x", "y", "z"), strict=True)
        ]
        pitch = truth["channels"]["theta"]["peak_deviation_after_onset"]
        pitch_std = standard["channels"]["theta"]["peak_deviation_after_onset"]
        lumped = runs[printed_key]["plants"]["rigid-lumped"]["channels"]
        lumped_worst = max(lumped[c]["final_error"] or math.inf for c in ("x", "y", "z"))
        holds = "holds" if max(errors) < HOLD_M else "does not hold"
        stopped = "" if truth["complete"] else f" (the run stopped: {truth['status']})"
        onset = truth["onset_s"]
        sentences.append(
            f"The printed law (27), with its floor on |e_dot|, {holds} position on the "
            f"multibody plant in {scenario}{stopped}: {_ending(truth, lumped_worst)}, "
            f"pitch peak after the onset ({_f(onset, 's')}) {_f(pitch, 'mrad', 1e3)} against "
            f"{_f(pitch_std, 'mrad', 1e3)} for the standard form."
        )
    term = coupling["lumped_term"]
    sentences.append(
        "The difference is what the coupling study measures: the arm's pitch moment on the "
        f"airframe changes by {coupling['headline']['exact_pitch_moment_range_n_m']:.2f} N m "
        "over the motion and is present before and after it, while the lumped term is a "
        f"{term['end_s'] - term['start_s']:g} s transient of at most {term['amplitude']:g}. An "
        "observer estimates that moment and the controller cancels it; a controller without "
        "one is left with the tilt it causes, which the lumped model does not show."
    )
    return " ".join(sentences)


FIDELITY_HEADER = (
    "| run | plant | x settling (2 %) | x peak after onset | z peak after onset "
    "| pitch peak after onset | x final error | observer RMS error, pitch, after onset "
    "| rotor samples at a limit |\n|---|---|---|---|---|---|---|---|---|"
)


def _scenario_lines(document: dict) -> str:
    return "\n".join(
        f"- `{name}`: {fault_text(doc)}; arm {arm_text(doc)}; {lumped_text(doc)} on the "
        f"lumped plants; {noise_text(doc)}; {doc['duration_s']:g} s at "
        f"{doc['control_rate_hz']:g} Hz."
        for name, doc in document["scenarios"].items()
    )


def fidelity_section(fidelity: dict, pages: list[str], coupling: dict) -> tuple[str, dict]:
    """The report's fidelity section and its headline numbers."""
    document = fidelity["document"]
    runs = document["runs"]
    rows, headline = [], {}
    for key, run in runs.items():
        for plant, m in run["plants"].items():
            ch = m["channels"]
            est = m["estimation_vs_true_gamma"]
            est_text = (
                "no observer" if est is None else f"{est['theta']['rms_error_after_onset']:.3g}"
            )
            rows.append(
                f"| {key} | {plant} | {_f(ch['x']['settling_time_s'], 's')} | "
                f"{_mm(ch['x']['peak_deviation_after_onset'])} | "
                f"{_mm(ch['z']['peak_deviation_after_onset'])} | "
                f"{_f(ch['theta']['peak_deviation_after_onset'], 'mrad', 1e3)} | "
                f"{_mm(ch['x']['final_error'])} | {est_text} | "
                f"{100 * m['rotors'].get('fraction_of_samples_saturated', 0.0):.2g} % |"
            )
        gap = run["gaps"]["rigid-lumped_minus_multibody"]
        headline[key] = {
            "x_peak_after_onset_gap_m": gap["x"]["peak_deviation_after_onset"],
            "x_final_error_gap_m": gap["x"]["final_error"],
            "theta_peak_after_onset_gap_rad": gap["theta"]["peak_deviation_after_onset"],
            "multibody_x_final_error_m": run["plants"]["multibody"]["channels"]["x"]["final_error"],
            "lumped_x_final_error_m": run["plants"]["rigid-lumped"]["channels"]["x"]["final_error"],
        }
    table = "\n".join(rows)
    figures = "\n".join(f"![{n}](fidelity/{n})" for n in document["figures"])
    links = "\n".join(f"- [{p}]({p})" for p in pages)
    conclusion = fidelity_conclusion(document, coupling)
    text = f"""## 3. Model fidelity: the same controller on plants of rising fidelity

Robot: **{document["robot"]}** ({document["robot_origin"]}). The scenarios, as the runs read
them:

{_scenario_lines(document)}

Four plants: `paper` ({document["paper_plant"]}), `rigid-lumped` (one rigid body with the
robot's total mass and airframe inertia, its rotor thrusts with their limits, the lumped
d_tau), `rigid-exact` (the airframe with the exact arm wrench of the scripted motion on all
six axes), `multibody` (Pinocchio: the free-flying airframe and the arm joints, rotor forces
at the rotor frames, the arm joints driven by computed torque along the cycloid). On the
three rotorcraft plants the controller runs as a cascade (position control -> thrust and
attitude references through a filter -> attitude control -> allocation); their attitude
metrics are measured against the commanded attitude. Every number is in
`fidelity/fidelity.json`, with the fidelity gap (rigid-lumped minus multibody, paper minus
multibody) for each metric.

**Conclusion.** {conclusion}

{FIDELITY_HEADER}
{table}

Meshcat replays (open in a browser; multibody solid, rigid-lumped ghost):

{links}

{figures}
"""
    return text, headline


VARIANTS_HEADER = (
    "| controller | variant | peak position error | RMS position error | peak attitude error "
    "| smallest rotor margin | observer's pitch estimate, RMS [rad/s^2] |\n"
    "|---|---|---|---|---|---|---|"
)


def variants_section(document: dict) -> str:
    """The report's section on observer against feed-forward (from
    ``fidelity/controller_variants.json``)."""
    variants = document["controller_variants"]
    scenario = variants["scenario"]
    rows = []
    for controller, by_variant in variants["variants"].items():
        for name, m in by_variant.items():
            rows.append(
                f"| {controller} | {name} | {_mm(m['position_error_peak_m'])} | "
                f"{_mm(m['position_error_rms_m'])} | "
                f"{_f(m['attitude_error_peak_rad'], 'mrad', 1e3)} | "
                f"{_f(m['rotor_margin_min_n'], 'N')} | "
                f"{m['observer_pitch_estimate_rms_rad_s2']:.3g} |"
            )
    table = "\n".join(rows)
    return f"""## 4. Observer or feed-forward? The controller question on the multibody plant

Scenario `{scenario["name"]}`: {scenario["description"]}; arm {arm_text(scenario)};
{noise_text(scenario)}; {scenario["duration_s"]:g} s. The exact feed-forward adds the arm
reaction Pinocchio predicts for the planned motion (RNEA at the measured attitude and rates,
all six axes); the lumped one adds the paper's d_tau; with both an observer and a
feed-forward the observer is told the feed-forward, so it estimates only the residual.
Errors after the arm starts; attitude against the commanded attitude.

**Conclusion.** {variants["conclusion"]}

{VARIANTS_HEADER}
{table}

![controller variants](fidelity/{variants["figure"]})
"""


def write_report(out_dir: Path, sections: list[str], summary: dict) -> None:
    """Write ``report.md`` and ``summary.json`` atomically."""
    header = f"""# aero_pin report

Generated by `aero-pin reproduce` (aero_pin {__version__}) for robot **{summary["robot"]}**.
Every number below is read from the JSON files next to this report; every figure is in this
folder.

"""
    atomic_write_text(out_dir / "report.md", header + "\n".join(sections))
    atomic_write_json(out_dir / "summary.json", summary)


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_arguments(parser)
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="shorten the fidelity study's runs to S seconds (a quick check; the paper "
        "reproduction always runs the paper's full scenarios)",
    )
    parser.add_argument(
        "--no-sweeps",
        action="store_true",
        help="leave out the coarse validity map and fault envelope (section 5)",
    )
    parser.add_argument(
        "--workers",
        type=_workers,
        default=None,
        metavar="N",
        help="Dask worker processes for the fidelity study's runs and the sweeps (default: "
        "one per core; 0 runs everything in this process)",
    )
    parser.add_argument("--out", required=True, type=Path, help="output folder")


def _workers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"--workers {text!r}: need an integer >= 0")
    return value


COUPLING_SCENARIO = "paper-exp1"
"""The scenario whose arm motion and lumped term the coupling study compares."""


def _run(args: argparse.Namespace) -> int:
    progress = Progress()
    robot = robot_from_args(args)
    coupling_scenario = load_scenario(COUPLING_SCENARIO)
    for name in (COUPLING_SCENARIO, *FIDELITY_SCENARIOS):
        require_arm_motion_fits(robot, load_scenario(name), "aero-pin reproduce")
    require_flyable(robot, "aero-pin reproduce (the fidelity study)")
    for name in FIDELITY_SCENARIOS:  # --duration: valid, and the logs fit, before any run
        check_scenario_memory(load_scenario(name), args.duration)
    with ExitStack() as stack:
        client = stack.enter_context(local_client(args.workers))
        # With workers, the fidelity study's runs start on them at once (the study gathers
        # them: submit_specs), and the coarse sweeps' points after them from a thread, while
        # this process runs the coupling study, the paper reproduction and draws the figures.
        started, sweeps = [], None
        if client is not None:
            started = submit_specs(fidelity_specs(robot, duration_s=args.duration), client)
            if not args.no_sweeps:
                sweeps = stack.enter_context(_in_background(run_coarse_sweeps, client))(
                    args.out, robot, client=client
                )
        progress(f"loaded {robot.name} ({robot.source}); coupling study ...")
        coupling = write_coupling(robot, args.out / "coupling", coupling_scenario)
        progress("coupling study done; paper reproduction (the paper's own model) ...")
        paper = write_paper(args.out / "paper", progress.nested())
        summary = {
            "aero_pin_version": __version__,
            "robot": robot.name,
            "robot_origin": robot.source,
            "coupling": coupling["headline"],
            "paper_claims": paper["summary"]["claims"],
            "claims": {
                c.id: {"verdict": c.verdict, "measured": c.measured} for c in paper["claims"]
            },
        }
        later = _fidelity_and_sweeps(
            args, robot, coupling, progress, client, summary, sweeps, started
        )
    sections = [coupling_section(coupling), paper_section(paper), *later]
    write_report(args.out, sections, summary)
    progress(f"wrote {args.out / 'report.md'} and {args.out / 'summary.json'}")
    return 0


def _fidelity_and_sweeps(
    args, robot, coupling, progress, client, summary, sweeps=None, started=None
):
    """The fidelity study, its meshcat pages, the controller variants and the coarse sweeps
    (their runs on ``client``'s workers, here when None; the sweeps' from the future
    ``sweeps`` when they were started in the background); returns the report sections and
    fills ``summary``. ``started``: the futures of the study's runs started early, held
    until the study has gathered them, then released (their results leave the workers)."""
    progress("fidelity study ...")
    fidelity = write_fidelity(
        args.out / "fidelity",
        progress.nested(),
        duration_s=args.duration,
        robot=robot,
        client=client,
    )
    if started is not None:
        started.clear()
    pages = []
    for scenario in fidelity["document"]["scenarios"]:
        for controller, observer, _ in PAIRS:
            plants = fidelity["study"][study_key(scenario, controller, observer)]
            page = f"{scenario}_{controller}_multibody_vs_lumped.html"
            truth, ghost = plants["multibody"]["result"], plants["rigid-lumped"]["result"]
            write_compare_page(truth, ghost, args.out / page, robot)
            pages.append(page)
    progress(f"wrote {', '.join(pages)}")
    text, headline = fidelity_section(fidelity, pages, coupling)
    summary["fidelity"] = headline
    sections = [text]
    if "controller_variants" in fidelity["document"]:
        sections.append(variants_section(fidelity["document"]))
        summary["controller_variants"] = fidelity["document"]["controller_variants"]["variants"]
    if not args.no_sweeps:
        progress("coarse sweeps: validity map and fault envelope ...")
        text, summary["sweeps"] = coarse_sweeps_section(
            args.out,
            robot,
            progress.nested(),
            workers=args.workers,
            client=client,
            computed=None if sweeps is None else sweeps.result(),
        )
        sections.append(text)
    return sections


@contextmanager
def _in_background(fn, client):
    """``start(*args, **kwargs)`` -> a future of ``fn(*args, **kwargs)`` run in a thread.

    ``fn`` waits on ``client``'s futures; if this block raises (an error, an interrupt), the
    client is closed first, which cancels them, so that the thread ends at once rather than
    when its runs would have finished."""
    with ThreadPoolExecutor(max_workers=1) as pool:
        try:
            yield lambda *args, **kwargs: pool.submit(fn, *args, **kwargs)
        except BaseException:
            client.close()
            raise


COMMAND = Command(
    name="reproduce",
    help="the main job: run every study and write report.md and summary.json",
    add_arguments=_add_arguments,
    run=_run,
)
