"""What one sweep point runs and measures, on a worker, from its run specs alone.

:func:`plan_point` (on the client) turns a point into a :class:`PointTask`: the TOML text of
each run spec it runs, labelled, and the point's key (a hash of those specs, the kind and its
options). :func:`compute_point` (on a worker, or in this process) rebuilds every robot from its
spec's URDF and sidecar text, runs, measures, and returns the point's record; any error or
divergence a kind does not treat as an outcome makes the record ``failed`` with its reason.

Kinds:

* ``runs``: every plant of ``[base] plants`` under every pair; per run the errors of
  :func:`aero_pin.metrics.run_errors`. A run that diverges fails the point.
* ``validity-map``: per pair, the truth (``multibody``) and the lumped plants: ``arm-ignored``
  (``rigid-lumped`` without an arm term: the arm as a mass at the CoM), ``pitch-exact``
  (``rigid-pitch-exact``: the exact pitch moment of the planned motion) and, at the base point
  (the paper's vehicle and motion), ``paper-dtau`` (``rigid-lumped`` with the scenario's d_tau);
  a run that diverges (leaves the flight envelope) is an outcome, not a failure;
  the closed-loop gaps (lumped minus truth, errors from the start of the arm motion: the
  hover before it lets the start settle) and whether the lumped prediction of the peak
  errors is within ``relative_tolerance`` (or ``position_tolerance_m`` / ``attitude_tolerance_rad``)
  of the truth (:func:`aero_pin.metrics.lumped_validity`); and the open-loop error of the
  lumped structure (:func:`aero_pin.metrics.open_loop_errors`).
* ``fault-envelope``: per pair, the one plant of ``[base] plants`` (default ``multibody``)
  under the point's rotor fault (or the vehicle's effects a point sets); survived or not
  (:func:`aero_pin.metrics.fault_survival`), peak errors after the onset, recovery time, yaw
  behaviour.

The metrics themselves live in :mod:`aero_pin.metrics`; this module picks the runs and names
the columns.
"""

from __future__ import annotations

import dataclasses
import math
import platform
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from aero_pin import __version__, interrupts
from aero_pin.exceptions import ConfigError, SimulationDiverged
from aero_pin.metrics import (
    LumpedTolerance,
    RunErrors,
    SurvivalEnvelope,
    fault_survival,
    lumped_validity,
    open_loop_errors,
    run_errors,
)
from aero_pin.robot.loader import AerialRobot
from aero_pin.robot.source import robot_from_source
from aero_pin.sim.spec import RunSpec
from aero_pin.sweep.point_specs import build_point, spec_identity
from aero_pin.sweep.quiet import kept_warnings
from aero_pin.sweep.spec import Point, SweepSpec, digest

POINT_VERSION = 3
"""Bumped when what a point measures changes (it is hashed into every key)."""

TRUTH = "multibody"
LUMPED_LABELS = ("arm-ignored", "pitch-exact", "paper-dtau")
"""The validity map's lumped plants, as their columns name them."""

VALIDITY_DEFAULTS = {**dataclasses.asdict(LumpedTolerance()), "open_loop_margin_s": 1.0}
"""The validity map's ``[study]`` options: the lumped tolerance and the open-loop margin [s]."""
ENVELOPE_DEFAULTS = dataclasses.asdict(SurvivalEnvelope())
"""The fault envelope's ``[study]`` options: the survival envelope."""
JUDGED_FROM = "judged_from_s"
"""The fault envelope's optional ``[study]`` option: the time [s] the survival is judged from
at a point with no fault (a map of the vehicle's effects); a point's fault onset comes first."""


class VersionMismatch(ConfigError):
    """A worker's toolkit versions are not the client's."""


def toolkit_versions() -> dict[str, str]:
    """What a point's numbers depend on: aero_pin, numpy, pinocchio."""
    return {"aero_pin": __version__, "numpy": np.__version__, "pinocchio": pin.__version__}


def pair_label(pair: str) -> str:
    """``"nftsmc + fto"`` -> ``"nftsmc+fto"`` (the column prefix)."""
    return pair.replace(" ", "")


@dataclass(frozen=True)
class RunEntry:
    """One run of a point: its pair, its label in the columns and its spec."""

    pair: str
    label: str
    spec_toml: str


@dataclass(frozen=True)
class PointTask:
    """Everything a worker needs for one point (plain, picklable)."""

    key: str
    index: int
    kind: str
    study: Mapping[str, Any]
    values: Mapping[str, Any]
    runs: tuple[RunEntry, ...]
    is_base: bool
    onset_s: float | None = None


def study_options(sweep: SweepSpec) -> dict:
    """The kind's options with their defaults filled in (hashed into every key)."""
    defaults = {"validity-map": VALIDITY_DEFAULTS, "fault-envelope": ENVELOPE_DEFAULTS}
    options = {**defaults.get(sweep.kind, {}), **dict(sweep.study)}
    known = {*defaults.get(sweep.kind, {}), "settle_s"}
    if sweep.kind == "fault-envelope":
        known.add(JUDGED_FROM)
        start = options.get(JUDGED_FROM, 0.0)
        if isinstance(start, bool) or not isinstance(start, int | float) or start < 0:
            raise ConfigError(
                f"{sweep.source}: [study] {JUDGED_FROM} = {start!r}: need a time >= 0 [s]"
            )
    unknown = sorted(set(options) - known)
    if unknown:
        raise ConfigError(
            f"{sweep.source}: unknown [study] option(s) {', '.join(unknown)} for kind "
            f"{sweep.kind!r}; known: {', '.join(sorted(known))}"
        )
    try:
        if sweep.kind == "validity-map":
            LumpedTolerance.from_options(options)
        elif sweep.kind == "fault-envelope":
            SurvivalEnvelope.from_options(options)
    except ConfigError as exc:
        raise ConfigError(f"{sweep.source}: [study] {exc}") from None
    return options


def plan_point(sweep: SweepSpec, point: Point) -> PointTask:
    """The task of ``point``: its run specs and its key.

    Raises:
        ConfigError: the point's values make no valid run spec.
    """
    options = study_options(sweep)
    plants = sweep.plants if sweep.kind in ("runs", "fault-envelope") else (TRUTH,)
    built = build_point(sweep, point, plants)
    entries: list[tuple[str, str, RunSpec]] = []
    for (plant, pair), spec in built.specs.items():
        if sweep.kind in ("runs", "fault-envelope"):
            entries.append((pair, plant, spec))
        else:
            ignored = spec.replace(
                plant="rigid-lumped",
                scenario=dataclasses.replace(spec.scenario, arm_term=None),
            )
            entries += [
                (pair, TRUTH, spec),
                (pair, "arm-ignored", ignored),
                (pair, "pitch-exact", ignored.replace(plant="rigid-pitch-exact")),
            ]
            if built.is_base and spec.scenario.arm_term is not None:
                entries.append((pair, "paper-dtau", spec.replace(plant="rigid-lumped")))
    key = digest(
        {
            "point_version": POINT_VERSION,
            "kind": sweep.kind,
            "study": options,
            "is_base": built.is_base,
            "runs": [[p, label, spec_identity(s)] for p, label, s in entries],
        }
    )[:32]
    runs = tuple(RunEntry(p, label, s.to_toml()) for p, label, s in entries)
    onset = sweep.point_values(point).get("fault.onset_s")
    return PointTask(
        key,
        point.index,
        sweep.kind,
        options,
        dict(point.values),
        runs,
        built.is_base,
        None if onset is None else float(onset),
    )


# -- on the worker -------------------------------------------------------------------------

_ROBOTS: dict[str, AerialRobot] = {}
_ROBOT_CACHE = 8


def _robot(spec: RunSpec) -> AerialRobot:
    """The spec's robot, rebuilt from its text once per process (Pinocchio's Model pickles,
    its Data and geometry data do not travel: every worker builds its own)."""
    sha = spec.robot.sha256
    if sha not in _ROBOTS:
        if len(_ROBOTS) >= _ROBOT_CACHE:
            _ROBOTS.pop(next(iter(_ROBOTS)))
        _ROBOTS[sha] = robot_from_source(spec.robot)
    return _ROBOTS[sha]


def run_entry(spec: RunSpec, robot: AerialRobot):
    """Run one entry (:func:`aero_pin.sim.runner.run`); returns ``(result, status)``, the
    partial result if it diverged."""
    from aero_pin.sim.runner import run

    try:
        return run(spec, robot).result, "ok"
    except SimulationDiverged as exc:
        return exc.partial, str(exc)


def _thrust_limits(spec: RunSpec) -> tuple[np.ndarray, np.ndarray]:
    """The rotors' thrust limits [N] of the spec's robot."""
    return _robot(spec).thrust_limits_n


def _errors_from(run: tuple[Any, RunSpec], from_s: float) -> RunErrors:
    """:func:`aero_pin.metrics.run_errors` of one ``(result, spec)`` from ``from_s`` [s] on."""
    result, spec = run
    return run_errors(result, _thrust_limits(spec), from_s)


def _onset(task: PointTask, scenario) -> float | None:
    """The fault's onset: ``fault.onset_s`` (also when its loss is 0 and nothing changes)."""
    if task.onset_s is not None:
        return task.onset_s
    later = [t for times in scenario.fault_schedule.change_times() for t in times if t > 0]
    if later:
        return min(later)
    start = task.study.get(JUDGED_FROM)
    return None if start is None else float(start)


def _measure(task: PointTask) -> dict[str, Any]:
    """The point's metrics, flat: ``{column: value}``."""
    metrics: dict[str, Any] = {}
    results: dict[tuple[str, str], tuple[Any, RunSpec]] = {}
    failures = []
    for entry in task.runs:
        spec = RunSpec.from_toml(entry.spec_toml, f"point {task.key}")
        result, status = run_entry(spec, _robot(spec))
        if result.spec is None:
            result = dataclasses.replace(result, spec=spec)
        results[(entry.pair, entry.label)] = (result, spec)
        if status != "ok" and task.kind == "runs":
            failures.append(f"{entry.label} ({entry.pair}): {status}")
    if failures:
        raise PointFailed("; ".join(failures))
    if task.kind == "runs":
        for (pair, label), (result, spec) in results.items():
            for name, value in run_errors(result, _thrust_limits(spec)).as_dict().items():
                metrics[f"{pair_label(pair)}.{label}.{name}"] = value
        return metrics
    if task.kind == "fault-envelope":
        for (pair, _), (result, spec) in results.items():
            onset = _onset(task, spec.scenario)
            if onset is None:
                raise ConfigError(
                    f"a fault-envelope point needs fault.onset_s (or [study] {JUDGED_FROM})"
                )
            envelope = SurvivalEnvelope.from_options(task.study)
            survived = fault_survival(result, onset, envelope, _thrust_limits(spec))
            for name, value in survived.as_dict().items():
                metrics[f"{pair_label(pair)}.{name}"] = value
        return metrics
    # validity-map
    first_spec = next(iter(results.values()))[1]
    open_loop = open_loop_errors(
        _robot(first_spec), first_spec.scenario, task.is_base, task.study["open_loop_margin_s"]
    )
    metrics |= {f"ol.{name}": value for name, value in open_loop.as_dict().items()}
    tolerance = LumpedTolerance.from_options(task.study)
    pairs = list(dict.fromkeys(pair for pair, _ in results))
    start = first_spec.scenario.arm_motion.start_s
    for pair in pairs:
        prefix = pair_label(pair)
        truth = _errors_from(results[(pair, TRUTH)], start)
        for name, value in truth.as_dict().items():
            metrics[f"{prefix}.{TRUTH}.{name}"] = value
        for label in LUMPED_LABELS:
            if (pair, label) not in results:
                for name in ("valid", "validity_ratio"):
                    metrics[f"{prefix}.{label}.{name}"] = None
                continue
            lumped = _errors_from(results[(pair, label)], start)
            for name, value in lumped.as_dict().items():
                metrics[f"{prefix}.{label}.{name}"] = value
            for name, value in lumped_validity(truth, lumped, tolerance).as_dict().items():
                metrics[f"{prefix}.{label}.{name}"] = value
    return metrics


class PointFailed(Exception):
    """A point's run diverged where the kind does not treat it as an outcome."""


def compute_point(task: PointTask, expected_versions: Mapping[str, str] | None = None) -> dict:
    """Run and measure one point; the record the store writes.

    Raises:
        VersionMismatch: this process's toolkit versions are not ``expected_versions`` (the
            client's); the point is not computed.
    """
    mine = toolkit_versions()
    if expected_versions is not None and dict(expected_versions) != mine:
        raise VersionMismatch(
            f"worker on {platform.node()} runs {mine}, the client {dict(expected_versions)}; "
            "install the same aero_pin (and numpy, pinocchio) on every worker"
        )
    started = time.perf_counter()
    try:
        metrics, status, reason = _measure(task), "ok", None
    except PointFailed as exc:
        metrics, status, reason = {}, "failed", f"diverged: {exc}"
    except Exception as exc:  # noqa: BLE001  (any error is the point's outcome, recorded)
        if interrupts.is_interrupt(exc):  # Ctrl-C inside compiled code: not the point's fault
            raise
        metrics, status, reason = {}, "failed", f"error: {type(exc).__name__}: {exc}"
    return {
        "key": task.key,
        "values": dict(task.values),
        "status": status,
        "reason": reason,
        "metrics": {k: _json_value(v) for k, v in metrics.items()},
        "versions": mine,
        "wall_time_s": time.perf_counter() - started,  # not checksummed, not in the table
        "host": platform.node(),
    }


def _json_value(value: Any) -> Any:
    if isinstance(value, bool | str) or value is None:
        return value
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def failed_record(point: Point, key: str, reason: str) -> dict:
    """The record of a point whose run specs could not be built (checked on the client)."""
    return {
        "key": key,
        "values": dict(point.values),
        "status": "failed",
        "reason": f"error: {reason}",
        "metrics": {},
        "versions": toolkit_versions(),
    }


def invalid_point_key(sweep: SweepSpec, point: Point) -> str:
    """The key of a point that has no run specs: a hash of the sweep and the point's values."""
    return digest(
        {
            "point_version": POINT_VERSION,
            "kind": sweep.kind,
            "invalid": True,
            "values": dict(point.values),
            "fixed": dict(sweep.fixed),
        }
    )[:32]


def plan_points(
    sweep: SweepSpec, points: Sequence[Point]
) -> list[tuple[Point, PointTask | None, str, str]]:
    """``[(point, task or None, key, reason)]``: a point whose values make no run spec gets no
    task and the reason (it is recorded as failed, the sweep goes on); a planned point's
    reason is ""."""
    study_options(sweep)
    out: list[tuple[Point, PointTask | None, str, str]] = []
    noted: list[warnings.WarningMessage] = []
    for point in points:
        with kept_warnings() as kept:
            try:
                task = plan_point(sweep, point)
                out.append((point, task, task.key, ""))
            except ConfigError as exc:
                out.append((point, None, invalid_point_key(sweep, point), str(exc)))
        noted += kept
    if noted:  # one line for the sweep, not one per point (a map of lags warns at most)
        more = f" (and so at {len(noted) - 1} more points)" if len(noted) > 1 else ""
        warnings.warn(f"{noted[0].message}{more}", noted[0].category, stacklevel=2)
    return out
