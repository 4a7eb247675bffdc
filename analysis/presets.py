"""``aero-pin presets``: the vehicle presets a scenario may name, with their values
(:mod:`aero_pin.vehicle.presets`)."""

from __future__ import annotations

import argparse

from aero_pin.cli import Command
from aero_pin.vehicle.presets import describe


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    """No options."""


def _run(args: argparse.Namespace) -> int:
    print(describe())
    return 0


COMMAND = Command(
    name="presets",
    help="the vehicle presets a scenario may name (preset = ...), with their values",
    add_arguments=_add_arguments,
    run=_run,
)
