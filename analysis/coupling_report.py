"""``aero-pin coupling``: the arm's exact wrench on the airframe against the paper's lumped term.

Writes ``coupling.json`` (headline numbers, per-axis statistics, pitch-moment split, CoM and
inertia shift) and ``coupling.png`` (exact wrench per axis against the lumped term).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from aero_pin import AerialRobot, __version__
from aero_pin.analysis.plotting import plt, save_figure
from aero_pin.cli import Command
from aero_pin.coupling.study import (
    AXES,
    CouplingStudy,
    lumped_term_of,
    run_coupling_study,
    summarize,
)
from aero_pin.io import atomic_write_json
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
    summary = write_coupling(robot, args.out, scenario)
    h = summary["headline"]
    print(
        f"exact pitch moment range {h['exact_pitch_moment_range_n_m']:.3f} N m vs lumped peak "
        f"{h['lumped_peak_torque_reading_n_m']:.3f} (torque reading) / "
        f"{h['lumped_peak_paper_reading_n_m']:.4f} N m (paper reading); wrote "
        f"{args.out / 'coupling.json'} and {args.out / 'coupling.png'}",
        file=sys.stdout,
    )
    return 0


COMMAND = Command(
    name="coupling",
    help="exact arm wrench on the airframe against the paper's lumped d_tau",
    add_arguments=_add_arguments,
    run=_run,
)

__all__ = ["COMMAND", "plot_coupling", "write_coupling"]
