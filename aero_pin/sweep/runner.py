"""Run a sweep on Dask distributed, resumably, and write its table.

:func:`run_sweep` expands the spec into points, plans each (its run specs and key), skips the
points whose trusted record is already in ``DIR/points``, and computes the rest:

* ``workers=0``: one after the other in this process (no Dask);
* ``scheduler="tcp://HOST:PORT"``: on an existing Dask cluster;
* otherwise on a ``LocalCluster`` of ``workers`` worker processes (default: one per core),
  one thread each, started and stopped here.

Before anything is submitted, every connected worker is asked for its toolkit versions
(aero_pin, numpy, pinocchio) and a worker that differs from this process is refused with its
address; each task checks again (a worker that joins later). Each record is written as it
arrives; a task lost with its worker is reported and left for the next run; Ctrl-C stops the
cluster and keeps every finished point. The table is written when every point has a record.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from aero_pin.exceptions import ConfigError
from aero_pin.sweep.points import (
    PointTask,
    VersionMismatch,
    compute_point,
    failed_record,
    plan_points,
    study_options,
    toolkit_versions,
)
from aero_pin.sweep.spec import SweepSpec, digest
from aero_pin.sweep.store import PointStore
from aero_pin.sweep.table import table_rows, write_table

EXIT_MISSING = 3
"""Exit status of ``aero-pin sweep`` when some points could not be computed (lost workers)."""


@dataclass
class SweepOutcome:
    """What a sweep run did.

    Attributes:
        folder: the output folder.
        n_points: points in the sweep.
        reused: points whose stored record was trusted and kept.
        computed: points computed by this run.
        failed: points whose record says ``failed`` (with its reason), stored or new.
        missing: ``{key: reason}`` of points not computed (a lost worker, a refused worker).
        untrusted: stored files that were not trusted and were recomputed, with why.
        foreign: point files in the folder that belong to no point of this sweep (ignored).
        columns, rows: the table (None while points are missing).
        wall_time_s: time spent computing.
    """

    folder: Path
    n_points: int
    reused: int = 0
    computed: int = 0
    failed: list[tuple[int, str]] = field(default_factory=list)
    missing: dict[str, str] = field(default_factory=dict)
    untrusted: list[str] = field(default_factory=list)
    foreign: list[str] = field(default_factory=list)
    columns: list[str] | None = None
    rows: list[dict[str, Any]] | None = None
    wall_time_s: float = 0.0

    @property
    def complete(self) -> bool:
        """Every point has a record (the table is written)."""
        return not self.missing


def sweep_digest(sweep: SweepSpec, planned) -> str:
    """The sweep's identity: its kind and options, its axes and every point's key and values."""
    return digest(
        {
            **sweep.identity(),
            "study": study_options(sweep),
            "axes": [a.name for a in sweep.axes],
            "points": [[key, dict(point.values)] for point, _, key, _ in planned],
        }
    )


class _Bar:
    """A tqdm bar (points done, failures, time left) or nothing."""

    def __init__(self, total: int, done: int, name: str, enabled: bool) -> None:
        self._bar = None
        if enabled:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total,
                initial=done,
                desc=name,
                unit="point",
                file=sys.stderr,
                dynamic_ncols=True,
                smoothing=0.1,
            )
        self.failures = 0

    def update(self, failed: bool) -> None:
        self.failures += bool(failed)
        if self._bar is not None:
            self._bar.set_postfix(failed=self.failures, refresh=False)
            self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _check_worker_versions(client, versions: dict) -> None:
    """Refuse any connected worker whose toolkit versions are not this process's."""
    reported = client.run(toolkit_versions)
    bad = {addr: v for addr, v in reported.items() if v != versions}
    if bad:
        lines = "; ".join(f"{addr} runs {v}" for addr, v in sorted(bad.items()))
        raise VersionMismatch(
            f"{len(bad)} of {len(reported)} Dask workers run other toolkit versions than this "
            f"client ({versions}): {lines}; install the same aero_pin, numpy and pinocchio on "
            "every worker"
        )


def _local_cluster(workers: int):
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",  # the scheduler and workers listen on the loopback only
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )


@contextmanager
def local_client(workers: int | None = None) -> Iterator:
    """A ``distributed.Client`` on a local cluster of ``workers`` processes (default one per
    core), closed on exit; ``None`` for ``workers = 0`` (run in this process)."""
    if workers == 0:
        yield None
        return
    from distributed import Client

    cluster = _local_cluster(workers or os.cpu_count() or 1)
    try:
        with Client(cluster) as client:
            yield client
    finally:
        cluster.close()


def run_sweep(
    sweep: SweepSpec,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    progress: bool = True,
    log: Callable[[str], None] | None = None,
) -> SweepOutcome:
    """Run (or resume) ``sweep`` into ``out_dir``; write the table when every point is done.

    Args:
        sweep: the parsed spec.
        out_dir: the sweep folder (``points/``, ``sweep-spec.json``, ``sweep.toml``,
            ``sweep.csv``, ``sweep.json``).
        workers: worker processes of the local cluster (default one per core); 0 runs the
            points in this process.
        scheduler: address of an existing Dask scheduler (``tcp://HOST:PORT``).
        client: an existing ``distributed.Client`` to use (it is not closed).
        progress: show a progress bar on stderr.
        log: one-line messages (default: none).

    Raises:
        ConfigError: the folder holds another sweep; both ``workers`` and ``scheduler``.
        VersionMismatch: a worker runs other toolkit versions.
    """
    say = log or (lambda message: None)
    if scheduler is not None and workers is not None:
        raise ConfigError("give either --workers N or --scheduler ADDRESS, not both")
    out_dir = Path(out_dir)
    points = sweep.points()
    study_options(sweep)
    planned = plan_points(sweep, points)
    store = PointStore(out_dir)
    with store.locked():
        return _run_locked(sweep, store, points, planned, workers, scheduler, client, progress, say)


def _run_locked(
    sweep: SweepSpec,
    store: PointStore,
    points: list,
    planned: list,
    workers: int | None,
    scheduler: str | None,
    client: Any,
    progress: bool,
    say: Callable[[str], None],
) -> SweepOutcome:
    """:func:`run_sweep` once the folder is locked."""
    out_dir = store.folder
    store.claim(
        sweep.name, sweep_digest(sweep, planned), len(points), sweep.text, sweep.robot_files()
    )
    outcome = SweepOutcome(out_dir, len(points))
    outcome.foreign = store.foreign([key for _, _, key, _ in planned])
    if outcome.foreign:
        say(f"ignoring {len(outcome.foreign)} point file(s) that are not this sweep's points")
    records: dict[str, dict] = {}
    todo: dict[str, PointTask] = {}
    for point, task, key, reason in planned:
        if key in records or key in todo:
            continue
        record, why = store.load(key, point.values)
        if why is not None:
            outcome.untrusted.append(why)
        if record is not None:
            records[key] = record
            outcome.reused += 1
        elif task is None:
            records[key] = failed_record(point, key, reason)
            store.write(records[key])
            outcome.computed += 1
        else:
            todo[key] = task
    if outcome.untrusted:
        say(
            f"recomputing {len(outcome.untrusted)} point file(s) not to be trusted: "
            + "; ".join(outcome.untrusted[:3])
            + (" ..." if len(outcome.untrusted) > 3 else "")
        )
    unique = len(records) + len(todo)
    bar = _Bar(unique, len(records), sweep.name, progress)
    bar.failures = sum(r["status"] == "failed" for r in records.values())
    started = time.perf_counter()

    def store_record(record: dict) -> None:
        store.write(record)
        records[record["key"]] = record
        outcome.computed += 1
        bar.update(record["status"] == "failed")

    versions = toolkit_versions()
    try:
        if todo and workers == 0 and client is None:
            for task in sorted(todo.values(), key=lambda t: t.index):
                store_record(compute_point(task, versions))
        elif todo:
            _run_on_dask(todo, versions, workers, scheduler, client, store_record, outcome, bar)
    finally:
        bar.close()
        outcome.wall_time_s = time.perf_counter() - started
    seen = set()
    for point, _, key, _ in planned:
        if key in records and key not in seen and records[key]["status"] == "failed":
            outcome.failed.append((point.index, records[key]["reason"]))
        seen.add(key)
    if outcome.missing:
        return outcome
    rows_in = [(point.index, point.values, records[key]) for point, _, key, _ in planned]
    outcome.columns, outcome.rows = table_rows([a.name for a in sweep.axes], rows_in)
    write_table(out_dir, sweep.name, sweep.kind, outcome.columns, outcome.rows)
    return outcome


def _run_on_dask(todo, versions, workers, scheduler, client, store_record, outcome, bar):
    from distributed import Client, as_completed

    cluster = own_client = None
    try:
        if client is None:
            if scheduler is not None:
                own_client = Client(scheduler, timeout="20s")
                own_client.wait_for_workers(1, timeout=60)
            else:
                n = workers if workers is not None else (os.cpu_count() or 1)
                cluster = _local_cluster(n)
                own_client = Client(cluster)
            client = own_client
        _check_worker_versions(client, versions)
        tasks = sorted(todo.values(), key=lambda t: t.index)
        futures = {
            client.submit(compute_point, task, versions, pure=False, priority=-task.index): task
            for task in tasks
        }
        try:
            for future in as_completed(futures):
                task = futures[future]
                try:
                    record = future.result()
                except VersionMismatch:
                    raise
                except Exception as exc:  # noqa: BLE001  (a lost worker: not the point's fault)
                    outcome.missing[task.key] = f"{type(exc).__name__}: {exc}"
                    bar.update(True)
                    continue
                store_record(record)
        finally:
            for future in futures:
                if not future.done():
                    future.cancel()
    finally:
        if own_client is not None:
            own_client.close()
        if cluster is not None:
            cluster.close()
