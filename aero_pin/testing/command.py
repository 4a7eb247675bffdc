"""``aero-pin validate``: every ``aero_pin.testing`` check on one robot, as a table.

Writes ``DIR/validation.json`` (every check's residual, tolerance, verdict and message) and
``DIR/validation.md`` (the table). Exit status: 0 when every check passes, 4 when any check
fails (one line per failed check on stderr), 2 for bad input (a missing or malformed URDF
or sidecar), as for every ``aero-pin`` command.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from aero_pin.cli import Command
from aero_pin.io import atomic_write_json, atomic_write_text
from aero_pin.robot.loader import EXAMPLE_ROBOTS, example_robot_urdf_path
from aero_pin.robot.source import SHIPPED_ROBOTS, resolve_robot
from aero_pin.testing.report import validate

EXIT_CHECK_FAILED = 4
"""Exit status when at least one check fails."""

ROBOTS = tuple(SHIPPED_ROBOTS)


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--urdf", type=Path, help="the robot's URDF (default: the default robot)")
    which.add_argument(
        "--robot", choices=ROBOTS, help="a shipped robot instead of --urdf (default: default)"
    )
    parser.add_argument(
        "--rotors", type=Path, help="its rotor sidecar (default: <urdf>.rotors.toml)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the random states (0)")
    parser.add_argument(
        "--hover-margin",
        type=float,
        default=0.0,
        help="fraction of each rotor's thrust range hover must leave free (default 0)",
    )
    parser.add_argument(
        "--require-rotor-loss-tolerance",
        action="store_true",
        help="fail when losing any single rotor loses hover with full attitude control "
        "(default: report it only)",
    )
    parser.add_argument("--out", required=True, type=Path, help="output folder")


def _run(args: argparse.Namespace) -> int:
    urdf, rotors, robot = args.urdf, args.rotors, None
    if args.robot in EXAMPLE_ROBOTS:  # their files: the sidecar-vs-URDF checks read them
        urdf = example_robot_urdf_path(args.robot)
        rotors = rotors if rotors is not None else EXAMPLE_ROBOTS[args.robot][1]
    elif args.robot not in (None, "default"):  # generated from parameters: no files to read
        robot = resolve_robot(args.robot)
    report = validate(
        urdf,
        rotors,
        robot=robot,
        seed=args.seed,
        hover_margin=args.hover_margin,
        max_fatal_rotor_losses=0 if args.require_rotor_loss_tolerance else None,
    )
    atomic_write_json(args.out / "validation.json", report.to_dict())
    atomic_write_text(args.out / "validation.md", report.to_markdown())
    for result in report.failed:
        print(f"aero-pin validate: FAIL {result.name}: {result.message}", file=sys.stderr)
    if report.not_run:
        print(
            f"aero-pin validate: {len(report.not_run)} checks not run: the model does not load",
            file=sys.stderr,
        )
    total = len(report.results) + len(report.not_run)
    wrote = f"wrote {args.out}/validation.json and validation.md"
    if report.passed:
        print(f"{report.robot}: all {total} checks pass; {wrote}")
        return 0
    print(f"{report.robot}: {len(report.failed)} of {total} checks fail; {wrote}")
    return EXIT_CHECK_FAILED


COMMAND = Command(
    name="validate",
    help="check a robot model (inertials, coupling, rotors, sidecar); write validation.json/.md",
    add_arguments=_add_arguments,
    run=_run,
    kept_exit_codes={0: True, EXIT_CHECK_FAILED: True},
)

__all__ = ["COMMAND", "EXIT_CHECK_FAILED"]
