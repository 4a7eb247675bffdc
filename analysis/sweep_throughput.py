"""Sweep throughput for ``aero-pin bench``: points per second on a local Dask cluster."""

from __future__ import annotations

import shutil
import tempfile
import time
import tomllib
from pathlib import Path

from aero_pin.sweep import parse_sweep, run_sweep
from aero_pin.sweep.runner import local_client


def sweep_throughput(points: int = 6, workers: int = 1, duration_s: float = 1.0) -> float:
    """Points per second of a sweep of ``points`` multibody runs (``paper-exp1`` shortened to
    ``duration_s``, NFTSMC + FTO, one noise seed per point) on a local cluster of ``workers``
    processes, measured from submission to the last point (the cluster is started and warmed
    up first)."""
    doc = {
        "name": "throughput",
        "kind": "runs",
        "base": {"scenario": "paper-exp1", "plants": ["multibody"], "pairs": ["nftsmc + fto"]},
        "set": {"scenario.duration_s": float(duration_s)},
        "axes": [{"name": "seed", "values": list(range(points))}],
    }
    sweep = parse_sweep(tomllib.loads(_toml(doc)), "throughput")
    folder = Path(tempfile.mkdtemp(prefix="aero_pin_sweep_bench_"))
    try:
        with local_client(workers or None) as client:
            client.run(_warm_up)
            started = time.perf_counter()
            run_sweep(sweep, folder, client=client, progress=False)
            return points / (time.perf_counter() - started)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _warm_up() -> None:
    """Import what a point runs (on each worker), so the timing leaves the imports out."""
    import aero_pin.plants.factory  # noqa: F401
    import aero_pin.sim.runner  # noqa: F401
    import aero_pin.sweep.points  # noqa: F401
    from aero_pin.sweep.point_specs import generated_robot  # noqa: F401


def _toml(doc: dict) -> str:
    import tomli_w

    return tomli_w.dumps(doc)
