"""``aero-pin simulate``: one scenario, one plant/controller/observer, results on disk.

Writes ``DIR/result.npz`` (the typed result with its run spec inside), ``DIR/spec.toml``
(the same run spec, readable; ``aero-pin simulate --spec DIR/spec.toml`` reruns it exactly)
and ``DIR/metrics.json`` (``channels.<x|y|z|phi|theta|psi>.settling_time_s`` is the 2 %
settling time, with the other metrics beside it). A diverged run (non-finite values, or
the vehicle out of the flight envelope ``aero_pin.sim.loop`` states) is written too, marked
``"complete": false`` (in the result and in the folder's ``manifest.json``), with its metrics
(a value that is not finite is written as ``null``), and the command exits with status 3.
A run whose logs would not fit in ``LOG_MEMORY_LIMIT_BYTES`` is refused before it starts.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from aero_pin.cli import Command
from aero_pin.control import CONTROLLER_NAMES
from aero_pin.control.allocation import ALLOCATIONS
from aero_pin.control.fault_detection import DEFAULT_FAULT_DETECTION_DELAY_S
from aero_pin.control.feedforward import FEEDFORWARD_NAMES
from aero_pin.exceptions import ConfigError, SimulationDiverged
from aero_pin.io import atomic_write_json, atomic_write_text, finite_or_null, read_text
from aero_pin.metrics import result_metrics
from aero_pin.observers import observer_names
from aero_pin.plants.factory import PLANT_NAMES
from aero_pin.robot.options import add_robot_arguments, robot_from_args, robot_given
from aero_pin.scenarios import list_scenarios, load_scenario
from aero_pin.sim.loop import check_run_memory
from aero_pin.sim.runner import run
from aero_pin.sim.spec import RunSpec, run_spec

EXIT_DIVERGED = 3


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenario",
        nargs="?",
        help=f"a shipped scenario ({', '.join(list_scenarios())}) or a TOML path",
    )
    parser.add_argument(
        "--spec",
        type=Path,
        default=None,
        help="rerun the run spec a previous run wrote (DIR/spec.toml); no other option",
    )
    parser.add_argument(
        "--plant", default=None, help=f"one of: {', '.join(PLANT_NAMES)} (default paper)"
    )
    parser.add_argument(
        "--controller",
        default=None,
        help=f"one of: {', '.join(CONTROLLER_NAMES)} (default nftsmc: the standard "
        "non-singular form)",
    )
    parser.add_argument(
        "--observer", default=None, help=f"one of: {', '.join(observer_names())} (default fto)"
    )
    parser.add_argument("--seed", type=int, default=None, help="noise seed (default: scenario's)")
    parser.add_argument(
        "--feedforward",
        default=None,
        choices=FEEDFORWARD_NAMES,
        help="feed-forward of the arm's effect: none (default), lumped (the paper's d_tau) or "
        "exact (Pinocchio's prediction for the planned motion); the observer sees the residual",
    )
    parser.add_argument(
        "--allocation",
        default=None,
        choices=ALLOCATIONS,
        help="the cascade's allocation: pinv (default, the paper's least-norm, blind to faults) "
        "or fault-aware (constrained least squares knowing the rotors' effectiveness, thrust "
        "and roll/pitch before yaw; docs/allocation.md)",
    )
    parser.add_argument(
        "--fault-detection-delay-s",
        type=float,
        default=None,
        metavar="S",
        help="how late the fault-aware allocation learns a rotor's effectiveness, a whole "
        f"number of control periods (default {DEFAULT_FAULT_DETECTION_DELAY_S:g} s)",
    )
    parser.add_argument(
        "--allow-import",
        action="append",
        default=[],
        metavar="MODULE",
        help="let --spec's own controller or observer be imported from MODULE (or a module "
        "inside it); repeatable. A spec is data: without this no code it names is imported "
        "(docs/trust.md)",
    )
    add_robot_arguments(parser)
    parser.add_argument("--out", required=True, type=Path, help="output folder")


def _spec_from_args(args: argparse.Namespace) -> RunSpec:
    if args.spec is not None:
        named = [
            f"--{key}"
            for key in (
                "plant",
                "controller",
                "observer",
                "feedforward",
                "allocation",
                "fault_detection_delay_s",
            )  # fmt: skip
            if getattr(args, key) is not None
        ]
        named += ["SCENARIO"] if args.scenario is not None else []
        named += ["--seed"] if args.seed is not None else []
        named += ["--robot/--urdf/--rotors"] if robot_given(args) else []
        named = [name.replace("_", "-") for name in named]
        if named:
            raise ConfigError(f"--spec reruns a spec as it is; drop {', '.join(named)}")
        text = read_text(args.spec, "run spec")
        return RunSpec.from_toml(text, str(args.spec), args.allow_import)
    if args.allow_import:
        raise ConfigError("--allow-import applies to --spec only (a spec's own parts)")
    if args.scenario is None:
        raise ConfigError("give a SCENARIO (a shipped name or a TOML path) or --spec PATH")
    scenario = load_scenario(args.scenario)
    seeds = None if args.seed is None else [args.seed]
    robot = robot_from_args(args)
    return run_spec(
        scenario,
        args.plant or "paper",
        args.controller or "nftsmc",
        args.observer or "fto",
        robot,
        seeds,
        feedforward=args.feedforward or "none",
        allocation=args.allocation or "pinv",
        fault_detection_delay_s=(
            DEFAULT_FAULT_DETECTION_DELAY_S
            if args.fault_detection_delay_s is None
            else args.fault_detection_delay_s
        ),
    )


def _run(args: argparse.Namespace) -> int:
    spec = _spec_from_args(args)
    check_run_memory(spec)
    try:
        result, code = run(spec).result, 0
    except SimulationDiverged as exc:
        if exc.partial is None:  # nothing was kept
            raise
        result, code = exc.partial, EXIT_DIVERGED
        print(f"aero-pin simulate: error: {exc} (partial result written)", file=sys.stderr)
    metrics = finite_or_null(result_metrics(result))
    result.save(args.out / "result.npz")
    atomic_write_text(args.out / "spec.toml", spec.to_toml())
    atomic_write_json(args.out / "metrics.json", metrics)
    print(f"{summary_line(metrics)}; wrote {args.out}/result.npz, spec.toml and metrics.json")
    return code


def summary_line(metrics: dict) -> str:
    """Per channel: the 2 % settling time [s] ("never" if not settled at the end) and the
    final error (mean |e| over the last second) [m | rad]."""

    def fmt(value: float | None, spec: str) -> str:
        return "never" if value is None else format(value, spec)

    parts = [
        f"{name} {fmt(ch['settling_time_s'], '.2f')} s / {fmt(ch['final_error'], '.2g')}"
        for name, ch in metrics["channels"].items()
    ]
    return "settling / final error: " + ", ".join(parts)


COMMAND = Command(
    name="simulate",
    help="simulate one scenario and write result.npz and metrics.json",
    add_arguments=_add_arguments,
    run=_run,
    kept_exit_codes={0: True, EXIT_DIVERGED: False},
)

__all__ = ["COMMAND"]
