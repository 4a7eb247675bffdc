"""The ``--workers N`` option of the commands that run more than one simulation."""

from __future__ import annotations

import argparse


def _workers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"--workers {text!r}: need an integer >= 0")
    return value


def add_workers_argument(parser: argparse.ArgumentParser, what: str) -> None:
    """``--workers N``: Dask worker processes for ``what`` (default one per core; 0 runs
    everything in this process, with the same numbers)."""
    parser.add_argument(
        "--workers",
        type=_workers,
        default=None,
        metavar="N",
        help=f"Dask worker processes for {what} (default: one per core; 0 runs everything in "
        "this process)",
    )
