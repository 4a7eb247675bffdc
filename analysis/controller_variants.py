"""The controller question on the multibody plant: observer, feed-forward, both or neither?

For each controller (NFTSMC, SMC) five variants fly the arm motion of ``paper-exp1`` on
``multibody``: the observer only (the paper's design), the exact feed-forward only, the
lumped feed-forward only, the exact feed-forward and the observer, and neither. The
scenario isolates the arm: ``paper-exp1`` with its fault removed, starting at the set-point,
the arm's cycloid (and the lumped term's window) moved to start at ``ARM_START_S``; noise as
in ``paper-exp1``. After the arm starts: peak and RMS position error [m], peak and RMS
attitude error against the commanded attitude [rad], the smallest rotor margin to a thrust
limit [N], and the observer's estimate on pitch (RMS, rad/s^2: what is left for it).

Writes ``controller_variants.json`` and ``controller_variants.png`` (the five variants side
by side); :func:`variants_conclusion` draws the designer's recommendation from the numbers.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from aero_pin.analysis.lost import is_lost, lost_text, stop_time
from aero_pin.analysis.plotting import plt, save_figure
from aero_pin.disturbances import NoFault
from aero_pin.io import atomic_write_json
from aero_pin.robot import AerialRobot
from aero_pin.scenarios import Scenario, load_scenario
from aero_pin.scenarios.document import scenario_document
from aero_pin.sim.parallel import run_specs
from aero_pin.sim.spec import run_label, run_spec

VARIANTS = (
    ("observer only", "fto", "none"),
    ("exact feed-forward only", "none", "exact"),
    ("lumped feed-forward only", "none", "lumped"),
    ("exact feed-forward + observer", "fto", "exact"),
    ("neither", "none", "none"),
)
"""(name, observer, feed-forward) of the five variants; the first is the paper's design."""

CONTROLLERS = ("nftsmc", "smc")
ARM_START_S = 2.0
DURATION_S = 8.0
PLANT = "multibody"


def arm_only_scenario(base: Scenario | None = None) -> Scenario:
    """``paper-exp1`` reduced to the arm question (module docstring)."""
    base = base or load_scenario("paper-exp1")
    shift = ARM_START_S - base.arm_motion.start_s
    return dataclasses.replace(
        base,
        name=f"{base.name}-arm-only",
        description=f"{base.name} without its fault, from the set-point, arm from {ARM_START_S} s",
        duration_s=DURATION_S,
        fault_schedule=NoFault(),
        x0=base.xd,
        arm_motion=dataclasses.replace(base.arm_motion, start_s=ARM_START_S),
        arm_term_start_s=base.arm_term_start_s + shift,
        arm_term_end_s=base.arm_term_end_s + shift,
    )


def _variant_metrics(result, limits, start_s: float) -> dict:
    after = result.t_s >= start_s
    position = np.linalg.norm(result.x[after, 0, :3] - result.target[0, :3], axis=1)
    reference = result.extra["attitude_reference_rad"][after, 0, :2]
    attitude = np.abs(reference - result.x[after, 0, 3:5]).max(axis=1)
    thrust = result.extra["rotor_thrust_n"][after, 0]
    margin = np.minimum(thrust - limits[0], limits[1] - thrust).min()
    estimate = result.gamma_hat[after, 0, 4]
    return {
        "complete": result.complete,
        "status": result.status,
        "stopped_at_s": stop_time(result),
        "position_error_peak_m": float(position.max()),
        "position_error_rms_m": float(np.sqrt(np.mean(position**2))),
        "attitude_error_peak_rad": float(attitude.max()),
        "attitude_error_rms_rad": float(np.sqrt(np.mean(attitude**2))),
        "rotor_margin_min_n": float(margin),
        "observer_pitch_estimate_rms_rad_s2": float(np.sqrt(np.mean(estimate**2))),
    }


def variant_specs(robot: AerialRobot, scenario: Scenario | None = None) -> tuple[list, list]:
    """``(cases, specs)``: every (controller, variant name, observer, feed-forward) and its
    run on the :data:`PLANT` plant, in order."""
    scenario = scenario or arm_only_scenario()
    cases = [(c, name, obs, ff) for c in CONTROLLERS for name, obs, ff in VARIANTS]
    specs = [run_spec(scenario, PLANT, c, obs, robot, feedforward=ff) for c, _, obs, ff in cases]
    return cases, specs


def run_variants(
    robot: AerialRobot, progress=print, scenario: Scenario | None = None, client=None
) -> dict:
    """Every (controller, variant) on the multibody plant: ``{controller: {variant: metrics}}``
    (on ``client``'s Dask workers when given)."""
    scenario = scenario or arm_only_scenario()
    cases, specs = variant_specs(robot, scenario)
    out: dict = {controller: {} for controller in CONTROLLERS}
    done = run_specs(specs, robot, client, progress)
    for (controller, name, observer, feedforward), (result, _) in zip(cases, done, strict=True):
        entry = _variant_metrics(result, robot.thrust_limits_n, scenario.arm_motion.start_s)
        entry["label"] = run_label(controller, observer, feedforward)
        out[controller][name] = entry
    return out


def plot_variants(variants: dict, path: Path, title: str) -> Path:
    """Peak position and attitude errors of the five variants, per controller (log scale)."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    names = [v[0] for v in VARIANTS]
    width = 0.8 / len(variants)
    for j, (key, unit, scale, label) in enumerate(
        (
            ("position_error_peak_m", "mm", 1e3, "peak position error after the arm starts"),
            ("attitude_error_peak_rad", "mrad", 1e3, "peak attitude error (vs commanded)"),
        )
    ):
        ax = axes[j]
        for i, (controller, by_variant) in enumerate(variants.items()):
            flew = [not is_lost(by_variant[n]) for n in names]
            values = [
                max(by_variant[n][key] * scale, 1e-4) if ok else np.nan
                for n, ok in zip(names, flew, strict=True)
            ]
            bars = ax.bar(np.arange(len(names)) + i * width, values, width, label=controller)
            for k, ok in enumerate(flew):  # a lost run has no bar: it says so instead
                if not ok:
                    at = by_variant[names[k]].get("stopped_at_s")
                    ax.annotate(
                        "lost" if at is None else f"lost\n{at:.3g} s",
                        (k + i * width, 0.02),
                        xycoords=("data", "axes fraction"),
                        ha="center",
                        fontsize=7,
                        color=bars.patches[k].get_facecolor(),
                    )
        ax.set_yscale("log")
        ax.set_xticks(np.arange(len(names)) + width * (len(variants) - 1) / 2)
        short = [n.replace("feed-forward", "FF").replace(" + ", "\n+ ") for n in names]
        ax.set_xticklabels([n.replace(" only", "\nonly") for n in short])
        ax.tick_params(axis="x", labelsize=8)
        ax.set_ylabel(f"{label} [{unit}]")
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=8)
    fig.suptitle(title + " (FF: feed-forward)")
    fig.tight_layout()
    return save_figure(fig, path)


def _mm(x: float) -> str:
    return f"{x * 1e3:.3g} mm"


def _controller_verdict(controller: str, by_variant: dict) -> str:
    """One controller's sentence: the best variant that flew to the end against the paper's
    choice, the lumped feed-forward against neither, and every variant that was lost."""
    paper = VARIANTS[0][0]
    flew = {n: m for n, m in by_variant.items() if not is_lost(m)}
    lost = [f"the {n} variant is {lost_text(m)}" for n, m in by_variant.items() if is_lost(m)]
    peak = {n: m["position_error_peak_m"] for n, m in flew.items()}
    if not flew:
        return f"With the {controller.upper()}, every variant is **lost**: " + "; ".join(lost) + "."
    best = min(peak, key=peak.get)
    verdict = (
        f"With the {controller.upper()}, the best is **{best}** (peak position error "
        f"{_mm(peak[best])} after the arm starts)"
    )
    if best == paper:
        verdict += ", the paper's own choice"
    elif paper in peak:
        ratio = peak[paper] / max(peak[best], 1e-12)
        verdict += f", {ratio:.3g}x smaller than the paper's observer alone ({_mm(peak[paper])})"
    lumped, neither = peak.get("lumped feed-forward only"), peak.get("neither")
    if lumped is not None and neither is not None:
        helps = "does nothing" if abs(lumped - neither) < 0.1 * neither else "helps"
        verdict += (
            f"; the lumped feed-forward {helps} ({_mm(lumped)} against {_mm(neither)} with neither)"
        )
    if lost:
        verdict += "; **lost**: " + "; ".join(lost)
    return verdict + "."


def variants_conclusion(variants: dict) -> str:
    """Which combination a designer should use, and by how much it beats the paper's choice
    (the observer only), per controller, from the numbers; a variant that was lost is named
    as lost and never ranked."""
    return " ".join(_controller_verdict(c, by_variant) for c, by_variant in variants.items())


def write_variants(out_dir: Path, robot: AerialRobot, progress=print, client=None) -> dict:
    """Run the variants (on ``client``'s Dask workers when given), write
    ``controller_variants.json`` and the figure; return the doc."""
    scenario = arm_only_scenario()
    variants = run_variants(robot, progress, scenario, client)
    figure = plot_variants(
        variants,
        out_dir / "controller_variants.png",
        f"{scenario.name}, {PLANT} plant, robot {robot.name}: observer vs feed-forward",
    )
    document = {
        "plant": PLANT,
        "robot": robot.name,
        "scenario": scenario_document(scenario),
        "variants": variants,
        "conclusion": variants_conclusion(variants),
        "figure": figure.name,
    }
    atomic_write_json(out_dir / "controller_variants.json", document)
    return document
