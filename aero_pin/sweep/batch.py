"""Decide groups of sweep points, each by all of its points, computing no more than needed.

A study that asks "is this value survived?" asks it of a group of points (every seed, every
rotor): the group is survived when every point is, and failed as soon as one point fails.
:func:`decide_groups` takes many groups at once (every bisection's next value), reuses the
points whose trusted record is in the store (:class:`~aero_pin.sweep.store.PointStore`),
computes the others on Dask (or here), writes each record as it arrives, and cancels the
points of a group that is already decided. A point two groups share (the same run spec, the
same key) is computed once.

Which points of a failed group were computed depends on the order they finished in; the
verdicts do not, and a rerun reuses whatever was stored.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from aero_pin.exceptions import ConfigError
from aero_pin.sweep.points import PointTask, compute_point, toolkit_versions
from aero_pin.sweep.runner import _check_worker_versions, local_client
from aero_pin.sweep.store import PointStore

Verdict = Callable[[dict], bool]
"""A point's record -> whether the point was survived."""


@dataclass
class BatchCounts:
    """What :func:`decide_groups` did, added up over calls.

    Attributes:
        reused: points whose stored record was trusted.
        computed: points computed.
        cancelled: points not computed because their group was decided without them.
        missing: ``{key: reason}`` of points lost with a worker (left for a rerun).
        untrusted: stored files that were not trusted (recomputed), with why.
    """

    reused: int = 0
    computed: int = 0
    cancelled: int = 0
    missing: dict[str, str] = field(default_factory=dict)
    untrusted: list[str] = field(default_factory=list)


@contextmanager
def study_client(
    workers: int | None = None, scheduler: str | None = None, client: Any = None
) -> Iterator[Any]:
    """The ``distributed.Client`` a study runs on: ``client`` itself (left open), one on the
    ``scheduler`` at ``tcp://HOST:PORT``, a local cluster of ``workers`` processes (default
    one per core), or None for ``workers = 0`` (in this process).

    Raises:
        ConfigError: both ``workers`` and ``scheduler``.
    """
    if scheduler is not None and workers is not None:
        raise ConfigError("give either --workers N or --scheduler ADDRESS, not both")
    if client is not None:
        yield client
    elif scheduler is not None:
        from distributed import Client

        with Client(scheduler, timeout="20s") as remote:
            remote.wait_for_workers(1, timeout=60)
            yield remote
    else:
        with local_client(workers if workers is not None else (os.cpu_count() or 1)) as local:
            yield local


def decide_groups(
    groups: Sequence[Sequence[PointTask]],
    store: PointStore,
    verdict: Verdict,
    client: Any = None,
    counts: BatchCounts | None = None,
    on_record: Callable[[dict], None] | None = None,
) -> list[bool | None]:
    """Whether each group is survived (every point) or not (one point): True, False, or None
    for a group left undecided by a lost point (``counts.missing``).

    Args:
        groups: the points of each group.
        store: where records are reused from and written to.
        verdict: a record -> survived (it may raise on a record that is no verdict).
        client: a ``distributed.Client``, or None to compute here, one point after another.
        counts: added to (module docstring).
        on_record: called with each record computed.
    """
    counts = counts if counts is not None else BatchCounts()
    records: dict[str, dict] = {}
    for group in groups:
        for task in group:
            if task.key in records:
                continue
            record, why = store.load(task.key, task.values)
            if why is not None:
                counts.untrusted.append(why)
            if record is not None:
                records[task.key] = record
                counts.reused += 1
    state: list[bool | None] = [None] * len(groups)

    def settle() -> None:
        for i, group in enumerate(groups):
            if state[i] is not None:
                continue
            known = [records[t.key] for t in group if t.key in records]
            if any(not verdict(r) for r in known):
                state[i] = False
            elif len(known) == len(group):
                state[i] = True

    def keep(record: dict) -> None:
        store.write(record)
        records[record["key"]] = record
        counts.computed += 1
        if on_record is not None:
            on_record(record)

    settle()
    versions = toolkit_versions()
    if client is None:
        for i, group in enumerate(groups):
            for task in group:
                if state[i] is not None:
                    break
                if task.key not in records:
                    keep(compute_point(task, versions))
                    settle()
        return state
    _on_dask(groups, records, state, settle, keep, client, versions, counts)
    return state


def _wanted(groups, state, records) -> dict[str, PointTask]:
    """The points still needed: of undecided groups, without a record."""
    out: dict[str, PointTask] = {}
    for i, group in enumerate(groups):
        if state[i] is None:
            for task in group:
                if task.key not in records:
                    out.setdefault(task.key, task)
    return out


def _on_dask(groups, records, state, settle, keep, client, versions, counts) -> None:
    from distributed import as_completed

    todo = _wanted(groups, state, records)
    if not todo:
        return
    _check_worker_versions(client, versions)
    futures = {
        client.submit(compute_point, task, versions, pure=False, priority=-rank): key
        for rank, (key, task) in enumerate(todo.items())
    }
    by_key = {key: future for future, key in futures.items()}
    dropped: set[str] = set()
    try:
        for future in as_completed(list(futures)):
            key = futures[future]
            if future.cancelled():
                continue
            try:
                record = future.result()
            except Exception as exc:  # noqa: BLE001  (a lost worker: not the point's fault)
                if type(exc).__name__ == "VersionMismatch":
                    raise
                counts.missing[key] = f"{type(exc).__name__}: {exc}"
                continue
            keep(record)
            settle()
            still = _wanted(groups, state, records)
            for other, pending in by_key.items():
                if other not in still and other not in records and other not in dropped:
                    dropped.add(other)
                    if not pending.done():
                        pending.cancel()
                        counts.cancelled += 1
            if all(s is not None for s in state):
                break
    finally:
        for future in futures:
            if not future.done():
                future.cancel()
