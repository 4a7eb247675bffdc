"""``aero-pin fidelity``: the same controller and observer on plants of rising fidelity.

For ``paper-exp1`` and ``paper-exp2`` (faults, arm motion, noise) and for NFTSMC + FTO and
SMC without observer, runs the five plants (``paper``, ``rigid-lumped``, ``rigid-exact``,
``multibody``, and ``vehicle`` with the preset :data:`VEHICLE_PRESET`) and writes
``fidelity.json`` (per plant: the tracking metrics, the observer's error against the plant's
true gamma, rotor saturation; and the fidelity gaps, lumped minus multibody and vehicle minus
multibody, for every metric) and figures (trajectories overlaid, rotor thrusts, observer
error).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from aero_pin import __version__
from aero_pin.analysis.controller_variants import variant_specs, write_variants
from aero_pin.analysis.fidelity_report import fidelity_body, variants_body
from aero_pin.analysis.lost import is_lost, lost_cell, stop_time
from aero_pin.analysis.plotting import channel_axis_label, plt, save_figure
from aero_pin.analysis.progress import Progress
from aero_pin.analysis.report_html import write_report_html
from aero_pin.analysis.workers import add_workers_argument
from aero_pin.cli import Command
from aero_pin.control.allocation import ALLOCATIONS
from aero_pin.io import atomic_write_json, atomic_write_text
from aero_pin.metrics import metric_gaps, result_metrics, rms_error_after, rotor_saturation
from aero_pin.params import CHANNELS
from aero_pin.robot import AerialRobot, load_robot
from aero_pin.robot.options import add_robot_arguments, robot_from_args
from aero_pin.scenarios import load_scenario
from aero_pin.scenarios.document import scenario_document
from aero_pin.sim.parallel import iter_runs
from aero_pin.sim.spec import PAPER_MODEL_NOTE, RunKey, run_label, run_spec
from aero_pin.studies import require_arm_motion_fits, require_flyable
from aero_pin.sweep.runner import local_client
from aero_pin.vehicle.presets import PRESETS, preset_tables, with_vehicle_preset

PLANTS = ("paper", "rigid-lumped", "rigid-exact", "multibody", "vehicle")
VEHICLE_PRESET = "px4-sih"
"""The vehicle rung's preset (:mod:`aero_pin.vehicle.presets`): the scenario's own tables over
it; PX4 SIH's 50 ms thrust time constant, the default of a widely flown simulator."""
SCENARIOS = ("paper-exp1", "paper-exp2")
PAIRS = (("nftsmc", "fto"), ("smc", "none"))
EXTRA_PAIRS = {"paper-exp1": (("nftsmc-printed", "fto"),)}
"""The printed law (27) runs on experiment 1 only: is it usable in the cascade?"""
TRUTH, LUMPED, VEHICLE = "multibody", "rigid-lumped", "vehicle"
SHOWN = ("x", "y", "z", "theta")
GAP_METRICS = (
    "settling_time_s",
    "overshoot_pct",
    "peak_deviation_after_onset",
    "recovery_time_s",
    "final_error",
    "chattering_hf_rms",
)


def _estimation(result, onset_s: float | None) -> dict | None:
    """RMS observer error against the plant's true gamma after the onset, per channel."""
    if onset_s is None or result.require_spec().observer.name == "none":
        return None
    if not (result.t_s >= onset_s).any():
        return None
    return {
        ch: {
            "rms_error_after_onset": rms_error_after(
                result.t_s, result.gamma_hat[:, 0, i], result.gamma_true[:, 0, i], onset_s
            )
        }
        for i, ch in enumerate(CHANNELS)
    }


def _plant_entry(plant: str, result, wall_s: float, robot: AerialRobot) -> dict:
    """One plant's result and its metrics."""
    metrics = result_metrics(result)
    metrics["estimation_vs_true_gamma"] = _estimation(result, metrics["onset_s"])
    limits = robot.thrust_limits_n if plant != "paper" else (-np.inf, np.inf)
    saturation = rotor_saturation(result, limits)
    metrics["rotors"] = {} if saturation is None else saturation.as_dict()
    metrics["wall_time_s"] = wall_s
    metrics["stopped_at_s"] = stop_time(result)
    return {"result": result, "metrics": metrics}


def gaps(by_plant: dict) -> dict:
    """Per channel and metric: rigid-lumped minus multibody, paper minus multibody, and what
    the vehicle adds (vehicle minus multibody)."""
    truth = by_plant[TRUTH]["metrics"]["channels"]
    out = {}
    for reference in (LUMPED, "paper"):
        other = by_plant[reference]["metrics"]["channels"]
        out[f"{reference}_minus_{TRUTH}"] = metric_gaps(other, truth, SHOWN, GAP_METRICS)
    vehicle = by_plant[VEHICLE]["metrics"]["channels"]
    out[f"{VEHICLE}_minus_{TRUTH}"] = metric_gaps(vehicle, truth, SHOWN, GAP_METRICS)
    return out


def _legend(plant: str, entry: dict) -> str:
    """A plant's legend entry: its name, and for a run that was lost when it was lost."""
    metrics = entry["metrics"]
    return f"{plant} ({lost_cell(metrics).strip('*')})" if is_lost(metrics) else plant


def _mark_onset(ax, onset_s: float | None) -> None:
    if onset_s is not None:
        ax.axvline(onset_s, color="grey", lw=0.8, ls="--", label=f"onset {onset_s:g} s")


def plot_overlay(by_plant: dict, path: Path, title: str) -> Path:
    """x, y, z, pitch of the five plants overlaid, the set-point and the fault onset marked."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    onset = next(iter(by_plant.values()))["metrics"]["onset_s"]
    for ax, ch in zip(axes.ravel(), SHOWN, strict=True):
        i = CHANNELS.index(ch)
        for plant, entry in by_plant.items():
            r = entry["result"]
            ax.plot(r.t_s, r.x[:, 0, i], lw=1.1, label=_legend(plant, entry))
        target = next(iter(by_plant.values()))["result"].target[0, i]
        ax.axhline(target, color="k", ls=":", lw=1, label="set-point")
        flew = [e["result"].x[:, 0, i] for e in by_plant.values() if not is_lost(e["metrics"])]
        if flew and len(flew) < len(by_plant):  # a lost run leaves the scale of the others
            lo, hi = min(target, *(f.min() for f in flew)), max(target, *(f.max() for f in flew))
            margin = 0.15 * (hi - lo) or 0.05
            ax.set_ylim(lo - margin, hi + margin)
        _mark_onset(ax, onset)
        ax.set_ylabel(channel_axis_label(ch))
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_rotors(by_plant: dict, path: Path, title: str, limits_n) -> Path:
    """Applied rotor thrusts as small multiples: one panel per rotor (shared axes), the
    rotorcraft plants overlaid in each, with the thrust limits and the onset."""
    shown = [p for p in PLANTS if "rotor_thrust_n" in by_plant[p]["result"].extra]
    n_rotors = by_plant[shown[0]]["result"].extra["rotor_thrust_n"].shape[2]
    cols = min(n_rotors, 4 if n_rotors % 4 == 0 else 3)
    rows = -(-n_rotors // cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.6 * cols, 2.4 * rows + 0.6), sharex=True, sharey=True, squeeze=False
    )
    low, high = (float(np.min(limits_n[0])), float(np.max(limits_n[1])))
    onset = next(iter(by_plant.values()))["metrics"]["onset_s"]
    for k, ax in enumerate(axes.ravel()):
        if k >= n_rotors:
            ax.set_visible(False)
            continue
        for plant in shown:
            r = by_plant[plant]["result"]
            ax.plot(
                r.t_s,
                r.extra["rotor_thrust_n"][:, 0, k],
                lw=0.9,
                label=_legend(plant, by_plant[plant]),
            )
        for limit in (low, high):
            ax.axhline(limit, color="r", lw=0.8, ls=":")
        _mark_onset(ax, onset)
        ax.set_title(f"rotor {k + 1}", fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("thrust [N]")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8)
    fig.suptitle(f"{title}: rotor thrusts (limits {low:g}-{high:g} N dotted)")
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return save_figure(fig, path)


def plot_estimation(by_plant: dict, path: Path, title: str) -> Path:
    """Observer error against each plant's true gamma, on x and pitch."""
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    onset = next(iter(by_plant.values()))["metrics"]["onset_s"]
    for ax, ch in zip(axes, ("x", "theta"), strict=True):
        i = CHANNELS.index(ch)
        for plant, entry in by_plant.items():
            r = entry["result"]
            ax.plot(
                r.t_s,
                r.gamma_hat[:, 0, i] - r.gamma_true[:, 0, i],
                lw=0.9,
                label=_legend(plant, entry),
            )
        _mark_onset(ax, onset)
        unit = "rad/s^2" if ch == "theta" else "m/s^2"
        ax.set_ylabel(f"{'pitch' if ch == 'theta' else ch}: gamma_hat - gamma [{unit}]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)


def study_key(scenario: str, controller: str, observer: str) -> str:
    """The key of one (scenario, controller, observer) in ``fidelity.json``'s ``runs``."""
    return str(RunKey(scenario, controller, observer))


def _study(
    robot: AerialRobot,
    scenarios: tuple[str, ...],
    duration_s: float | None,
    allocation: str = "pinv",
):
    """``(scenarios by name, cases, specs)``: the study's (scenario, controller, observer)
    cases and their runs, one per plant of :data:`PLANTS`, in order; checked first. The
    rotorcraft plants allocate with ``allocation``; the paper plant, which has no rotors,
    with its own least-norm inverse."""
    require_flyable(robot, "the fidelity study")
    loaded = {}
    for name in scenarios:
        scenario = load_scenario(name)
        if duration_s is not None:
            scenario = dataclasses.replace(scenario, duration_s=duration_s)
        require_arm_motion_fits(robot, scenario, "the fidelity study")
        loaded[name] = scenario
    cases = [
        (name, controller, observer)
        for name in loaded
        for controller, observer in PAIRS + EXTRA_PAIRS.get(name, ())
    ]
    on_vehicle = {name: with_vehicle_preset(s, VEHICLE_PRESET) for name, s in loaded.items()}
    specs = [
        run_spec(
            on_vehicle[name] if plant == VEHICLE else loaded[name],
            plant,
            controller,
            observer,
            robot,
            allocation=allocation if plant != "paper" else "pinv",
        )  # fmt: skip
        for name, controller, observer in cases
        for plant in PLANTS
    ]
    return loaded, cases, specs


def fidelity_specs(
    robot: AerialRobot,
    scenarios: tuple[str, ...] = SCENARIOS,
    duration_s: float | None = None,
    allocation: str = "pinv",
) -> list:
    """The runs :func:`write_fidelity` makes (with ``variants``, the controller variants'
    too), for starting them early (:func:`aero_pin.sim.parallel.submit_specs`)."""
    return _study(robot, scenarios, duration_s, allocation)[2] + variant_specs(robot)[1]


def write_fidelity(
    out_dir: Path,
    progress=print,
    scenarios: tuple[str, ...] = SCENARIOS,
    duration_s: float | None = None,
    robot: AerialRobot | None = None,
    variants: bool = True,
    client=None,
    allocation: str = "pinv",
) -> dict:
    """Run the study; write ``fidelity.json`` and the figures; return the in-memory study.

    ``duration_s`` shortens every scenario (quick checks); ``robot`` is the robot the
    rotorcraft plants fly (default: the toolkit's hexarotor); ``variants`` also runs the
    observer / feed-forward comparison on the multibody plant
    (:mod:`aero_pin.analysis.controller_variants`, ``controller_variants.json``).
    ``client``: a ``distributed.Client`` whose workers run the simulations (all of them at
    once; the numbers are the same as run here). ``allocation``: the rotorcraft plants'
    (``pinv``, the paper's, or ``fault-aware``: :mod:`aero_pin.control.allocation`).
    """
    robot = robot or load_robot()
    loaded, cases, specs = _study(robot, scenarios, duration_s, allocation)
    study, figures = {}, []
    done = iter_runs(specs, robot, client, progress)  # a case's figures while the next run
    for name, controller, observer in cases:
        by_plant = {plant: _plant_entry(plant, *next(done), robot) for plant in PLANTS}
        stem = f"{name}_{controller}"
        label = f"{name}, {run_label(controller, observer)}, robot {robot.name}"
        figures += [
            plot_overlay(by_plant, out_dir / f"{stem}_channels.png", label).name,
            plot_rotors(
                by_plant, out_dir / f"{stem}_rotors.png", label, robot.thrust_limits_n
            ).name,
        ]
        if observer != "none":
            figures.append(
                plot_estimation(by_plant, out_dir / f"{stem}_estimation.png", label).name
            )
        study[study_key(name, controller, observer)] = by_plant
    document = {
        "aero_pin_version": __version__,
        "robot": robot.name,
        "robot_origin": robot.source,
        "paper_plant": PAPER_MODEL_NOTE,
        "scenarios": {name: scenario_document(s) for name, s in loaded.items()},
        "plants": list(PLANTS),
        "allocation": allocation,
        "vehicle_preset": {
            "name": VEHICLE_PRESET,
            "description": PRESETS[VEHICLE_PRESET]["description"],
            "tables": preset_tables(VEHICLE_PRESET),
        },
        "figures": figures,
        "runs": {
            key: {
                "plants": {p: e["metrics"] for p, e in by_plant.items()},
                "gaps": gaps(by_plant),
            }
            for key, by_plant in study.items()
        },
    }
    if variants:
        document["controller_variants"] = write_variants(out_dir, robot, progress, client)
        figures.append(document["controller_variants"]["figure"])
    atomic_write_json(out_dir / "fidelity.json", document)
    return {"document": document, "study": study}


def fidelity_report(document: dict) -> str:
    """``report.md`` of ``aero-pin fidelity``: the study's scenarios, conclusion, table and
    figures, and the controller variants when they ran."""
    text = f"""# Model fidelity: the same controller on plants of rising fidelity

Generated by `aero-pin fidelity` (aero_pin {__version__}) for robot **{document["robot"]}**.
Every number below is read from `fidelity.json` beside this report; every figure is in this
folder.

{fidelity_body(document, None)}"""
    if "controller_variants" in document:
        text += (
            "\n## Observer or feed-forward? The controller question on the multibody plant\n\n"
            + variants_body(document["controller_variants"])
        )
    return text


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_arguments(parser)
    add_workers_argument(parser, "the study's runs")
    parser.add_argument("--out", required=True, type=Path, help="output folder")
    parser.add_argument(
        "--allocation",
        choices=ALLOCATIONS,
        default="pinv",
        help="the rotorcraft plants' allocation (default pinv, the paper's; fault-aware: "
        "knows each rotor's effectiveness after a detection delay)",
    )


def _run(args: argparse.Namespace) -> int:
    progress = Progress()
    robot = robot_from_args(args)
    with local_client(args.workers) as client:
        fidelity = write_fidelity(
            args.out, progress, robot=robot, client=client, allocation=args.allocation
        )
    write_report_html(
        atomic_write_text(args.out / "report.md", fidelity_report(fidelity["document"]))
    )
    progress(f"wrote {args.out / 'report.md'} (and .html) and {args.out / 'fidelity.json'}")
    return 0


COMMAND = Command(
    name="fidelity",
    help="the controller on plants of rising fidelity: paper, rigid-lumped, rigid-exact, "
    "multibody, vehicle",
    add_arguments=_add_arguments,
    run=_run,
)
