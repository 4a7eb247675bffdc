"""``aero-pin coupling``: the arm's exact wrench on the airframe against the paper's lumped term.

Writes ``coupling.json`` (headline numbers, per-axis statistics, pitch-moment split, CoM and
inertia shift), ``coupling.png`` (exact wrench per axis against the lumped term) and
``report.md`` (the numbers in words, the table and the figure).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from aero_pin import AerialRobot, __version__
from aero_pin.analysis.plotting import plt, save_figure
from aero_pin.analysis.report_html import write_report_html
from aero_pin.cli import Command
from aero_pin.coupling.study import (
    AXES,
    CouplingStudy,
    lumped_term_of,
    run_coupling_study,
    summarize,
)
from aero_pin.io import atomic_write_json, atomic_write_text
from aero_pin.params import VehicleParams
from aero_pin.robot.options import add_robot_arguments, robot_from_args
from aero_pin.scenarios import Scenario, load_scenario
from aero_pin.studies import fit_arm_motion

_UNITS = {"fx": "N", "fy": "N", "fz": "N", "tx": "N m", "ty": "N m", "tz": "N m"}


def plot_coupling(study: CouplingStudy, path: Path, robot_name: str) -> Path:
    """Exact reaction wrench per axis (fixed and free airframe) against the lumped d_tau."""
    fig, axes = plt.subplots(3, 2, figsize=(11, 8.5), sharex=True)
    t = study.t_s
    for i, (name, ax) in enumerate(zip(AXES, axes.T.ravel(), strict=True)):
        ax.plot(t, study.fixed.exact[:, i], label="exact, airframe fixed (g on)", lw=1.6)
        ax.plot(t, study.fixed.static[:, i], "--", label="static part (fixed)", lw=1.0)
        ax.plot(t, study.free.exact[:, i], label="exact, airframe free (g = 0)", lw=1.2)
        if name == "ty":
            ax.plot(t, study.lumped_torque_n_m, "k:", label="lumped d_tau, torque reading")
            ax.plot(t, study.lumped_paper_n_m, "m:", label="lumped, paper reading (Iyy d_tau)")
        else:
            ax.axhline(0.0, color="k", ls=":", lw=1.0, label="lumped (none on this axis)")
        ax.set_ylabel(f"{name} [{_UNITS[name]}]")
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    handles, labels = axes[1, 1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8)
    fig.suptitle(f"{robot_name}: arm reaction on the airframe (body frame, about its CoM)")
    fig.tight_layout(rect=(0, 0.07, 1, 0.96))
    return save_figure(fig, path)


def coupling_body(summary: dict, folder: str = "") -> str:
    """The coupling study in words, without its heading, drawn from ``coupling.json``'s
    numbers (the figure's path prefixed with ``folder``, e.g. ``"coupling/"``)."""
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
    robot = f"**{summary['robot']}** ({summary['robot_origin']})"
    return f"""Robot: {robot}; arm mass {summary["arm_mass_kg"]:.3g} kg.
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

![coupling]({folder}coupling.png)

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


def coupling_report(summary: dict) -> str:
    """``report.md`` of ``aero-pin coupling``: the study's numbers in words, its table and its
    figure."""
    return f"""# The lumped arm term against the exact coupling

Generated by `aero-pin coupling` (aero_pin {__version__}) for robot **{summary["robot"]}**.
Every number below is read from `coupling.json` beside this report.

{coupling_body(summary)}"""


def write_coupling(robot: AerialRobot, out_dir: Path, scenario: Scenario) -> dict:
    """Run the study along ``scenario``'s arm motion against its lumped term, and write
    ``coupling.json`` and ``coupling.png`` into ``out_dir``. The motion is the scenario's,
    resolved to the robot's arm (docs/design.md 2.3)."""
    scenario = fit_arm_motion(robot, scenario, "the coupling study")
    study = run_coupling_study(
        robot, scenario.arm_motion, dt_s=scenario.dt_s, lumped=lumped_term_of(scenario)
    )
    summary = summarize(study)
    summary = {
        "robot": robot.name,
        "robot_origin": robot.source,
        "scenario": scenario.name,
        "paper_vehicle": {
            "total_mass_kg": VehicleParams().total_mass_kg,
            "inertia_kg_m2": list(VehicleParams().inertia_kg_m2),
        },
        "aero_pin_version": __version__,
        **summary,
    }
    plot_coupling(study, out_dir / "coupling.png", robot.name)
    atomic_write_json(out_dir / "coupling.json", summary)
    return summary


def write_coupling_report(robot: AerialRobot, out_dir: Path, scenario: Scenario) -> dict:
    """:func:`write_coupling`, and ``report.md`` (and ``report.html``, the figure inline)
    beside its JSON and figure."""
    summary = write_coupling(robot, out_dir, scenario)
    write_report_html(atomic_write_text(out_dir / "report.md", coupling_report(summary)))
    return summary


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_arguments(parser)
    parser.add_argument(
        "--scenario",
        default="paper-exp1",
        help="scenario whose arm motion and lumped term are compared (default paper-exp1)",
    )
    parser.add_argument("--out", required=True, type=Path, help="output folder")


def _run(args: argparse.Namespace) -> int:
    robot = robot_from_args(args)
    scenario = fit_arm_motion(robot, load_scenario(args.scenario), "the coupling study")
    summary = write_coupling_report(robot, args.out, scenario)
    h = summary["headline"]
    print(
        f"exact pitch moment range {h['exact_pitch_moment_range_n_m']:.3f} N m vs lumped peak "
        f"{h['lumped_peak_torque_reading_n_m']:.3f} (torque reading) / "
        f"{h['lumped_peak_paper_reading_n_m']:.4f} N m (paper reading); wrote "
        f"{args.out / 'report.md'}, {args.out / 'coupling.json'} and {args.out / 'coupling.png'}",
        file=sys.stdout,
    )
    return 0


COMMAND = Command(
    name="coupling",
    help="exact arm wrench on the airframe against the paper's lumped d_tau",
    add_arguments=_add_arguments,
    run=_run,
)

__all__ = ["COMMAND", "coupling_body", "coupling_report", "plot_coupling", "write_coupling"]
