"""``aero-pin motor-lag``: how much rotor lag and sensing delay the shipped controller survives.

The shipped cascade (NFTSMC + FTO, gains sized for the robot) flies the ``vehicle`` plant
with its rotors lagging their command (:mod:`aero_pin.vehicle.rotor_dynamics`) or its state
seen late (:mod:`aero_pin.vehicle.sensing`), one run per case, in two scenarios:

* ``hover-swing``: noise-free hover at the set-point with one arm swing (``paper-exp1``'s
  target and arm motion, started at 1 s; no fault, no lumped term, no noise), 10 s; the pitch
  peak to peak over 5-10 s, after the swing: the oscillation the loop keeps up (a limit
  cycle, when the lag makes one);
* ``paper-exp1`` as shipped, cut to 8 s (before its fault); the pitch peak to peak over
  4-8 s.

A run that leaves the flight envelope is reported as lost, with the time and the reason,
never with a number. The time constants are the same up and down, plus the RotorS Firefly's
asymmetric pair (12.5 ms up, 25 ms down: rotors_simulator, ``firefly.xacro``). The study
writes ``motor_lag.json`` and ``motor_lag.md`` (a table, with a sentence on where the
controller stops).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np

from aero_pin.analysis.progress import Progress
from aero_pin.cli import Command
from aero_pin.control.sizing import sized_controller
from aero_pin.control.vehicle_model import VehicleModel, vehicle_margin
from aero_pin.disturbances import NoFault
from aero_pin.exceptions import VehicleMarginWarning
from aero_pin.io import atomic_write_json, atomic_write_text
from aero_pin.scenarios import Scenario, load_scenario
from aero_pin.sim.parallel import run_specs
from aero_pin.sim.result import SimResult
from aero_pin.sim.spec import RunSpec, run_spec
from aero_pin.vehicle.rotor_dynamics import RotorDynamics
from aero_pin.vehicle.sensing import Sensing

Lag = tuple[float, float] | None
"""Rotor time constants (up, down) [s], or None for ideal rotors."""

CASES: tuple[tuple[Lag, float], ...] = (
    (None, 0.0),
    ((0.0125, 0.0125), 0.0),
    ((0.0125, 0.025), 0.0),
    ((0.025, 0.025), 0.0),
    ((0.03, 0.03), 0.0),
    ((0.04, 0.04), 0.0),
    ((0.05, 0.05), 0.0),
    ((0.072, 0.072), 0.0),
    ((0.1, 0.1), 0.0),
    ((0.15, 0.15), 0.0),
    (None, 0.01),
    (None, 0.02),
    ((0.05, 0.05), 0.01),
    ((0.05, 0.05), 0.02),
)
"""The cases flown: the rotor time constants and the sensing delay [s]. 50 ms is about
PX4's SIH simulator's motor time constant (its ``SIH_T_TAU`` default), 72 ms a small
quadrotor's; 50 ms with a 10 ms delay is a PX4-like vehicle."""

WINDOWS_S = {"hover-swing": (5.0, 10.0), "paper-exp1": (4.0, 8.0)}
"""The window [s] of each scenario's pitch peak to peak."""


def scenarios() -> dict[str, Scenario]:
    """The two scenarios of the study (module docstring)."""
    exp1 = load_scenario("paper-exp1")
    hover = dataclasses.replace(
        exp1,
        name="hover-swing",
        description="hover at the set-point, one arm swing, no fault, no noise",
        duration_s=10.0,
        x0=exp1.xd,
        v0=(0.0,) * 6,
        fault_schedule=NoFault(),
        arm_term=None,
        noise_bound=(0.0,) * 6,
        arm_motion=dataclasses.replace(exp1.arm_motion, start_s=1.0),
    )
    return {"hover-swing": hover, "paper-exp1": dataclasses.replace(exp1, duration_s=8.0)}


def lag_label(lag: Lag, delay_s: float = 0.0) -> str:
    """``none``, ``25 ms``, ``12.5 ms up / 25 ms down``, ``none, delay 10 ms``."""
    if lag is None:
        text = "none"
    else:
        up, down = (f"{1e3 * t:g} ms" for t in lag)
        text = up if lag[0] == lag[1] else f"{up} up / {down} down"
    return text if delay_s == 0.0 else f"{text}, delay {1e3 * delay_s:g} ms"


def study_specs(robot=None) -> list[tuple[str, Lag, float, RunSpec]]:
    """``(scenario, lag, delay, spec)`` of every run (the vehicle rule's warnings, for the
    lags it cannot keep its margin on, are :func:`rule_of`'s to report)."""
    out = []
    for name, scenario in scenarios().items():
        for lag, delay in CASES:
            flown = dataclasses.replace(
                scenario,
                rotor_dynamics=None if lag is None else RotorDynamics(*lag),
                sensing=Sensing(delay_s=delay) if delay else None,
            )
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", VehicleMarginWarning)
                spec = run_spec(flown, "vehicle", "nftsmc", "fto", robot=robot)
            out.append((name, lag, delay, spec))
    return out


def rule_of(spec: RunSpec, robot=None) -> dict:
    """What the cascade's vehicle rule (:mod:`aero_pin.control.vehicle_model`) made of a
    run's vehicle: the shipped gains' attitude rate, the phase margin they keep as they are
    and as the rule runs them (its time scale), and whether that meets the rule."""
    vehicle = VehicleModel.of(spec.scenario)
    if vehicle is None:
        return {"time_scale": 1.0, "phase_margin_deg": 90.0, "holds": True}
    loaded = robot or spec.make_robot()
    margin = vehicle_margin(
        sized_controller("nftsmc", loaded).gains, vehicle, spec.timing.dt_s, resize=True
    )
    assert margin is not None  # the NFTSMC's gains are the rule's
    return {
        "time_scale": margin.time_scale,
        "phase_margin_deg": math.degrees(margin.scaled_phase_margin_rad),
        "unscaled_phase_margin_deg": math.degrees(margin.phase_margin_rad),
        "holds": margin.holds,
    }


def measure(result: SimResult, window_s: tuple[float, float]) -> dict:
    """The run's pitch peak to peak in ``window_s`` [mrad], its position error at the end of
    the window [m], and whether it was lost (the time and the reason)."""
    t = result.t_s
    start, end = window_s
    inside = (t >= start) & (t <= end)
    lost = not result.complete
    pitch = result.x[inside, 0, 4]
    error = np.linalg.norm(result.x[inside, 0, :3] - result.target[0, :3], axis=1)
    return {
        "complete": bool(result.complete),
        "status": result.status,
        "lost_at_s": float(t[-1]) if lost else None,
        "window_s": list(window_s),
        "pitch_p2p_mrad": None if lost else 1e3 * float(pitch.max() - pitch.min()),
        "final_position_error_m": None if lost else float(error[-1]),
    }


def _cell(entry: dict) -> str:
    if not entry["complete"]:
        return f"lost at {entry['lost_at_s']:.2f} s"
    return f"{entry['pitch_p2p_mrad']:.3g}"


def _rule_cell(rule: dict | None) -> str:
    """``1x, 90 deg``; ``0.85x, 45 deg``; a margin the rule cannot keep is marked."""
    if rule is None:
        return "n/a"
    text = f"{rule['time_scale']:.2g}x, {rule['phase_margin_deg']:.3g} deg"
    return text if rule["holds"] else f"{text} (**below the rule's 45 deg**, warned)"


def table_markdown(rows: list[dict]) -> str:
    """The study's table: one row per lag, a pitch peak to peak (or "lost at") per scenario."""
    lines = [
        "| rotor time constant, sensing delay | the cascade's rule: attitude speed, phase margin "
        "| hover after an arm swing: pitch p2p, 5-10 s (mrad) "
        "| paper-exp1: pitch p2p, 4-8 s (mrad) | paper-exp1: position error at 8 s (mm) |",
        "|---|---|---|---|---|",
    ]
    for row in rows:
        exp1 = row["paper-exp1"]
        peak = (
            f"{1e3 * exp1['final_position_error_m']:.3g}"
            if exp1["complete"]
            else f"lost at {exp1['lost_at_s']:.2f} s"
        )
        lines.append(
            f"| {row['lag']} | {_rule_cell(row.get('rule'))} | {_cell(row['hover-swing'])} "
            f"| {_cell(exp1)} | {peak} |"
        )
    return "\n".join(lines)


HELD_MRAD = 10.0
"""A hover whose pitch peak to peak after the swing stays below this [mrad] is "held"; a
complete run above it is "a limit cycle" (chosen: ten times the attitude noise a small
vehicle's estimator shows at rest is a visible oscillation)."""


def _outcome(row: dict) -> str:
    """One case in words: held / limit cycle with its number, or lost with its time."""
    kind = verdict(row)
    if kind == "lost":
        where = next(s for s in WINDOWS_S if not row[s]["complete"])
        return f"lost ({where}, at {row[where]['lost_at_s']:.2f} s)"
    return f"{kind} ({row['hover-swing']['pitch_p2p_mrad']:.3g} mrad in hover)"


def verdict(row: dict) -> str:
    """``held``, ``limit cycle`` or ``lost`` for one lag (module docstring)."""
    if not all(row[s]["complete"] for s in WINDOWS_S):
        return "lost"
    return "held" if row["hover-swing"]["pitch_p2p_mrad"] < HELD_MRAD else "limit cycle"


def conclusion(rows: list[dict]) -> str:
    """Where the controller stops, from the numbers."""
    lagged = [r for r in rows if r["lag_s"] is not None and not r["delay_s"]]
    by_verdict: dict[str, list[dict]] = {"held": [], "limit cycle": [], "lost": []}
    for row in lagged:
        by_verdict[verdict(row)].append(row)
    ideal = rows[0]
    parts = [
        "On ideal rotors the shipped cascade holds the hover to "
        f"{ideal['hover-swing']['pitch_p2p_mrad']:.2g} mrad of pitch peak to peak after the "
        "arm swing."
    ]
    if by_verdict["held"]:
        worst = max(by_verdict["held"], key=lambda r: (max(r["lag_s"]), min(r["lag_s"])))
        parts.append(
            f"It holds it (below {HELD_MRAD:g} mrad) up to a rotor time constant of "
            f"{worst['lag']} ({worst['hover-swing']['pitch_p2p_mrad']:.3g} mrad)."
        )
    else:
        parts.append(f"It holds it below {HELD_MRAD:g} mrad at none of the lags flown.")
    if by_verdict["limit cycle"]:
        cycles = ", ".join(
            f"{r['lag']} ({r['hover-swing']['pitch_p2p_mrad']:.3g} mrad)"
            for r in by_verdict["limit cycle"]
        )
        parts.append(f"It stays upright but keeps up a pitch oscillation at {cycles}.")
    if by_verdict["lost"]:
        first = min(by_verdict["lost"], key=lambda r: (max(r["lag_s"]), min(r["lag_s"])))
        where = [s for s in WINDOWS_S if not first[s]["complete"]]
        parts.append(
            f"From {first['lag']} on it loses the vehicle ({where[0]}: "
            f"{first[where[0]]['status']})."
        )
    for row in rows:
        if row["delay_s"]:
            parts.append(f"With {row['lag']}: {_outcome(row)}.")
    parts.append(
        "The cascade knows its vehicle's rotor time constant and sensing delay: its observer is "
        "told the input the rotors are modelled to make, as late as the measurement, and its "
        "attitude channels run as fast as a 45 deg phase margin against the lag and the delay "
        "allows (docs/design.md 4.14)."
    )
    warned = [r["lag"] for r in rows if r.get("rule") and not r["rule"]["holds"]]
    if warned:
        parts.append(
            f"The rule cannot keep its margin at {', '.join(warned)} and said so when the run "
            "was specified."
        )
    return " ".join(parts)


def write_motor_lag(out_dir: Path, progress=None, robot=None, client=None) -> dict:
    """Run the study and write ``motor_lag.json`` and ``motor_lag.md`` in ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    planned = study_specs(robot)
    results = run_specs([spec for *_, spec in planned], robot, client, progress)
    by_lag: dict[str, dict] = {}
    for (name, lag, delay, spec), (result, _) in zip(planned, results, strict=True):
        label = lag_label(lag, delay)
        row = by_lag.setdefault(label, {"lag": label, "lag_s": lag, "delay_s": delay})
        row[name] = measure(result, WINDOWS_S[name])
        row.setdefault("rule", rule_of(spec, robot))
    rows = list(by_lag.values())
    document = {
        "controller": "cascade NFTSMC + FTO (gains sized for the robot)",
        "plant": "vehicle",
        "windows_s": WINDOWS_S,
        "rows": rows,
        "conclusion": conclusion(rows),
    }
    atomic_write_json(out_dir / "motor_lag.json", document)
    text = (
        "# Rotor lag against the shipped controller\n\n"
        + table_markdown(rows)
        + "\n\n"
        + document["conclusion"]
        + "\n"
    )
    atomic_write_text(out_dir / "motor_lag.md", text)
    return document


def vehicle_section(document: dict, folder: str = "vehicle") -> str:
    """The main report's section on the vehicle plant: the study's table and conclusion."""
    return f"""## 6. A real vehicle: rotors that lag, a state that arrives late

The toolkit's top rung, the `vehicle` plant, is the multibody plant plus the effects a real
vehicle adds (`[rotor_dynamics]`, `[sensing]`, `[wind]`, `[aero]` in a scenario; all off in the
paper's scenarios, where it is the multibody plant bit for bit). Here the shipped
controller, the {document["controller"]}, flies it with its rotors lagging their command or
its state seen late, in a hover after an arm swing and on paper-exp1 (cut to 8 s, before
its fault); a run that leaves the flight envelope is marked lost, with the time. From
`{folder}/motor_lag.json` (`aero-pin motor-lag`).

{table_markdown(document["rows"])}

{document["conclusion"]}
"""


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, type=Path, help="output folder")


def _run(args: argparse.Namespace) -> int:
    progress = Progress()
    document = write_motor_lag(args.out, progress)
    progress(f"wrote {args.out / 'motor_lag.md'}")
    print(table_markdown(document["rows"]))
    return 0


COMMAND = Command(
    name="motor-lag",
    help="the shipped controller on the vehicle plant with its rotors lagging: a table",
    add_arguments=_add_arguments,
    run=_run,
)

__all__ = ["COMMAND", "write_motor_lag"]
