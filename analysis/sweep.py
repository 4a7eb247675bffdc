"""``aero-pin sweep``: run a sweep spec on Dask, write its table, its figures and a report.

``aero-pin sweep SPEC.toml|validity-map|fault-envelope --out DIR [--workers N | --scheduler
tcp://HOST:PORT]`` runs (or resumes) the sweep (:mod:`aero_pin.sweep`) and writes, beside
``DIR/points/`` and the table (``sweep.csv``, ``sweep.json``), the study's figures and
``DIR/report.md`` (:mod:`aero_pin.analysis.sweep_report`). ``aero-pin sweep margins`` (and
``margins-coarse``) runs the margins study instead (:mod:`aero_pin.analysis.margins`: a
bisection per controller and factor, not a grid), with ``--controller``, ``--factor`` and the
robot options.

The sweep analysis modules:

* ``sweep_columns``: the table's column names and readers;
* ``sweep_validity`` / ``sweep_envelope``: the validity map's and the fault envelope's
  headline numbers and text;
* ``sweep_figures``: their figures;
* ``sweep_report``: a finished sweep's figures and ``report.md``;
* ``sweep_coarse``: the coarse sweeps of ``aero-pin reproduce`` and their report section;
* ``sweep_throughput``: points per second, for ``aero-pin bench``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from aero_pin.analysis import margins
from aero_pin.analysis.sweep_report import write_study_outputs
from aero_pin.cli import Command
from aero_pin.exceptions import ConfigError
from aero_pin.limits import MAX_SWEEP_POINTS
from aero_pin.robot.options import add_robot_arguments, robot_from_args, robot_given
from aero_pin.sweep import load_sweep, run_sweep
from aero_pin.sweep.runner import EXIT_MISSING


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "spec",
        help="a sweep spec .toml, or a shipped study: validity-map, "
        "fault-envelope (and their -coarse versions), margins, margins-coarse",
    )
    parser.add_argument("--out", required=True, type=Path, help="the sweep folder (resumable)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: one per core; 0: in this process)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run on an existing Dask scheduler",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--max-points",
        type=int,
        default=MAX_SWEEP_POINTS,
        metavar="N",
        help=f"refuse a sweep of more points (default {MAX_SWEEP_POINTS})",
    )
    study = parser.add_argument_group("margins and margins-coarse only")
    study.add_argument(
        "--controller",
        action="append",
        metavar="LABEL",
        help='a controller variant to fly (repeatable; default all): "nftsmc + fto", '
        '"smc + none", "nftsmc + fto + fault-aware"',
    )
    study.add_argument(
        "--factor",
        action="append",
        metavar="NAME",
        help="a factor to bisect (repeatable; default all): motor_time_constant_s, "
        "sensing_delay_s, gust_m_s, payload_mass_kg, rotor_loss",
    )
    add_robot_arguments(parser)


def _run(args: argparse.Namespace) -> int:
    if args.workers is not None and args.workers < 0:
        raise ConfigError(f"--workers {args.workers}: need 0 or more")
    if margins.is_margins(args.spec):
        return margins.run_command(args, robot_from_args(args) if robot_given(args) else None)
    if args.controller or args.factor or robot_given(args):
        raise ConfigError(
            f"--controller, --factor and the robot options are for the margins studies; "
            f"{args.spec!r} names its own robot and pairs"
        )
    sweep = load_sweep(args.spec, max_points=args.max_points)
    outcome = run_sweep(
        sweep,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
        log=lambda m: print(f"aero-pin sweep: {m}", file=sys.stderr),
    )
    if not outcome.complete:
        example = next(iter(outcome.missing.values()))
        print(
            f"aero-pin sweep: {len(outcome.missing)} point(s) could not be computed (e.g. "
            f"{example}); the others are stored: rerun the same command to finish",
            file=sys.stderr,
        )
        return EXIT_MISSING
    headline, _, _ = write_study_outputs(sweep, outcome, Path(args.out))
    print(
        f"{sweep.name}: {outcome.n_points} points ({outcome.reused} reused, {outcome.computed} "
        f"computed, {len(outcome.failed)} failed) in {outcome.wall_time_s:.1f} s; wrote "
        f"{args.out}/sweep.csv, sweep.json, report.md"
    )
    print(headline)
    return 0


COMMAND = Command(
    name="sweep",
    help="run a sweep (validity-map, fault-envelope or a spec .toml) on Dask, resumably",
    add_arguments=_add_arguments,
    run=_run,
    # the sweep folder is its own transaction (every point is written atomically and kept on
    # Ctrl-C, a rerun resumes), so it is not swapped into place as a whole
    writes_folder=False,
)
