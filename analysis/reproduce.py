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
from aero_pin.analysis.fidelity import SCENARIOS as FIDELITY_SCENARIOS
from aero_pin.analysis.fidelity import fidelity_specs, study_key, write_fidelity
from aero_pin.analysis.fidelity_report import (
    PAIRS,
    fidelity_conclusion,  # noqa: F401 (the report's conclusion, also importable from here)
    fidelity_section,
    pair_clauses,
    variants_section,
)
from aero_pin.analysis.paper_report import write_paper
from aero_pin.analysis.progress import Progress
from aero_pin.analysis.report_summary import summary_section
from aero_pin.analysis.sweep_coarse import coarse_sweeps_section, run_coarse_sweeps
from aero_pin.analysis.workers import add_workers_argument
from aero_pin.cli import Command
from aero_pin.io import atomic_write_json, atomic_write_text
from aero_pin.robot.options import add_robot_arguments, robot_from_args
from aero_pin.scenarios import load_scenario
from aero_pin.sim.loop import check_scenario_memory
from aero_pin.sim.parallel import submit_specs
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
    add_workers_argument(parser, "the fidelity study's runs and the sweeps")
    parser.add_argument("--out", required=True, type=Path, help="output folder")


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
    sections = [
        summary_section(summary, paper["summary"]["figures"]),
        coupling_section(coupling),
        paper_section(paper),
        *later,
    ]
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
    summary["fidelity_findings"] = pair_clauses(fidelity["document"])
    sections = [text]
    if "controller_variants" in fidelity["document"]:
        sections.append(variants_section(fidelity["document"]))
        variants = fidelity["document"]["controller_variants"]
        summary["controller_variants"] = variants["variants"]
        summary["controller_variants_conclusion"] = variants["conclusion"]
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
