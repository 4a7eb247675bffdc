"""Many independent runs at once: on a Dask client's workers, or one after the other here.

:func:`run_specs` takes run specs and returns their results in the same order. On a Dask
client each spec travels as its TOML text (robot included) and the worker rebuilds
everything from it, so a result is the same bits wherever it ran (the runs are
deterministic; tested). A run that diverges returns its partial result (``complete`` False),
as the studies want it. :func:`submit_specs` starts runs on the workers ahead of the
:func:`run_specs` that wants them, so that a job can compute something else meanwhile.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Sequence

from aero_pin.exceptions import SimulationDiverged
from aero_pin.robot.loader import AerialRobot
from aero_pin.sim.result import SimResult
from aero_pin.sim.runner import run
from aero_pin.sim.spec import RunSpec

_ROBOTS: dict[str, AerialRobot] = {}
"""Robots a worker has built, by the SHA-256 of their files (a worker runs many specs)."""


def run_one(spec: RunSpec, robot: AerialRobot | None = None) -> tuple[SimResult, float]:
    """``(result, wall seconds)`` of ``spec``; the partial result if it diverged."""
    started = time.perf_counter()
    try:
        result = run(spec, robot).result
    except SimulationDiverged as exc:
        if exc.partial is None:  # nothing was kept
            raise
        result = exc.partial
    return result, time.perf_counter() - started


def run_spec_text(text: str, allow_import: tuple[str, ...] = ()) -> tuple[SimResult, float]:
    """A worker's task: :func:`run_one` of the run spec in ``text`` (TOML), its parts allowed
    to import what the client's spec allowed (``allow_import``, docs/trust.md)."""
    spec = RunSpec.from_toml(text, allow_import=allow_import)
    robot = _ROBOTS.get(spec.robot.sha256)
    if robot is None:
        robot = _ROBOTS[spec.robot.sha256] = spec.make_robot()
    return run_one(spec, robot)


def run_specs(
    specs: Sequence[RunSpec],
    robot: AerialRobot | None = None,
    client=None,
    progress: Callable[[str], None] | None = None,
) -> list[tuple[SimResult, float]]:
    """``(result, wall seconds)`` of every spec, in order.

    Args:
        specs: the runs.
        robot: the already loaded robot of the specs (used when running here).
        client: a ``distributed.Client``: the runs go to its workers; None runs them here.
        progress: one line per run (here) or one for the batch (on Dask).
    """
    return list(iter_runs(specs, robot, client, progress))


def iter_runs(
    specs: Sequence[RunSpec],
    robot: AerialRobot | None = None,
    client=None,
    progress: Callable[[str], None] | None = None,
) -> Iterator[tuple[SimResult, float]]:
    """:func:`run_specs`'s results one at a time, in order, each as soon as it is done (on a
    client every run is started at once), so that a caller can use the first ones while the
    others run."""
    say = progress or (lambda message: None)
    if client is None:
        for spec in specs:
            say(spec.title)
            yield run_one(spec, robot)
        return
    workers = len(client.scheduler_info().get("workers", {}))
    say(f"{len(specs)} runs on {workers} Dask worker{'s' if workers != 1 else ''} ...")
    for future in submit_specs(specs, client):
        yield future.result()


def submit_specs(specs: Sequence[RunSpec], client) -> list:
    """Start every spec on ``client``'s workers now; returns their futures.

    A task's key is its spec's TOML text (``pure``: a run is deterministic), so while these
    futures are held, a :func:`run_specs` of the same specs on this client gathers these runs
    rather than starting them again; a spec given twice runs once (and :func:`run_specs`
    returns that one result, the same object, at both places).
    """
    texts = [spec.to_toml() for spec in specs]
    allowed = [tuple(sorted(spec.allowed_imports)) for spec in specs]
    return client.map(run_spec_text, texts, allowed, pure=True)
