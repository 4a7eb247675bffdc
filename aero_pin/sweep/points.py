"""What one sweep point runs and measures, on a worker, from its run specs alone.

:func:`plan_point` (on the client) turns a point into a :class:`PointTask`: the TOML text of
each run spec it runs, labelled, and the point's key (a hash of those specs, the kind and its
options). :func:`compute_point` (on a worker, or in this process) rebuilds every robot from its
spec's URDF and sidecar text, runs, measures, and returns the point's record; any error or
divergence a kind does not treat as an outcome makes the record ``failed`` with its reason.

Kinds:

* ``runs``: every plant of ``[base] plants`` under every pair; per run the errors of
  :func:`run_errors`. A run that diverges fails the point.
* ``validity-map``: per pair, the truth (``multibody``) and the lumped plants: ``arm-ignored``
  (``rigid-lumped`` without an arm term: the arm as a mass at the CoM), ``pitch-exact``
  (``rigid-pitch-exact``: the exact pitch moment of the planned motion) and, at the base point
  (the paper's vehicle and motion), ``paper-dtau`` (``rigid-lumped`` with the scenario's d_tau);
  a run that diverges (leaves the flight envelope) is an outcome, not a failure;
  the closed-loop gaps (lumped minus truth, errors from the start of the arm motion: the
  hover before it lets the start settle) and whether the lumped prediction of the peak
  errors is within ``relative_tolerance`` (or ``position_tolerance_m`` / ``attitude_tolerance_rad``)
  of the truth; and the open-loop error of the lumped structure (:func:`open_loop_errors`).
* ``fault-envelope``: per pair, ``multibody`` under the point's rotor fault; survived or not
  (:func:`survival`), peak errors after the onset, recovery time, yaw behaviour.
"""

from __future__ import annotations

import dataclasses
import math
import platform
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from aero_pin import __version__, interrupts
from aero_pin.coupling.study import AXES, LumpedTerm, _trace, lumped_term_of
from aero_pin.exceptions import ConfigError, SimulationDiverged
from aero_pin.robot.loader import AerialRobot
from aero_pin.robot.source import robot_from_source
from aero_pin.sim.spec import RunSpec
from aero_pin.sweep.spec import Point, SweepSpec, build_point, digest, spec_identity

POINT_VERSION = 1
"""Bumped when what a point measures changes (it is hashed into every key)."""

TRUTH = "multibody"
LUMPED_LABELS = ("arm-ignored", "pitch-exact", "paper-dtau")
"""The validity map's lumped plants, as their columns name them."""

VALIDITY_DEFAULTS = {
    "relative_tolerance": 0.2,
    "position_tolerance_m": 1e-3,
    "attitude_tolerance_rad": 1e-3,
    "open_loop_margin_s": 1.0,
}
ENVELOPE_DEFAULTS = {
    "position_limit_m": 0.25,
    "tilt_limit_rad": 0.35,
    "yaw_limit_rad": 0.5,
    "pinned_limit_s": 0.5,
    "recovery_position_m": 0.01,
    "recovery_tilt_rad": 0.02,
}
SATURATION_MARGIN_N = 1e-6
"""A rotor is at a limit when within this of it [N]."""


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
    """One run of a point: its pair, its label in the columns, its spec, and the study plant
    that replaces the spec's plant (None: the spec's own)."""

    pair: str
    label: str
    spec_toml: str
    variant: str | None = None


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
    unknown = sorted(set(options) - known)
    if unknown:
        raise ConfigError(
            f"{sweep.source}: unknown [study] option(s) {', '.join(unknown)} for kind "
            f"{sweep.kind!r}; known: {', '.join(sorted(known))}"
        )
    return options


def plan_point(sweep: SweepSpec, point: Point) -> PointTask:
    """The task of ``point``: its run specs and its key.

    Raises:
        ConfigError: the point's values make no valid run spec.
    """
    options = study_options(sweep)
    plants = sweep.plants if sweep.kind == "runs" else (TRUTH,)
    built = build_point(sweep, point, plants)
    entries: list[tuple[str, str, RunSpec, str | None]] = []
    for (plant, pair), spec in built.specs.items():
        if sweep.kind == "runs":
            entries.append((pair, plant, spec, None))
        elif sweep.kind == "fault-envelope":
            entries.append((pair, TRUTH, spec, None))
        else:
            ignored = spec.replace(
                plant="rigid-lumped",
                scenario=dataclasses.replace(spec.scenario, arm_term=None),
            )
            entries += [
                (pair, TRUTH, spec, None),
                (pair, "arm-ignored", ignored, None),
                (pair, "pitch-exact", ignored, "rigid-pitch-exact"),
            ]
            if built.is_base and spec.scenario.arm_term is not None:
                entries.append((pair, "paper-dtau", spec.replace(plant="rigid-lumped"), None))
    key = digest(
        {
            "point_version": POINT_VERSION,
            "kind": sweep.kind,
            "study": options,
            "is_base": built.is_base,
            "runs": [[p, label, spec_identity(s), v] for p, label, s, v in entries],
        }
    )[:32]
    runs = tuple(RunEntry(p, label, s.to_toml(), v) for p, label, s, v in entries)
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


def run_entry(spec: RunSpec, variant: str | None, robot: AerialRobot):
    """Run one entry; returns ``(result, status)``, the partial result if it diverged."""
    from aero_pin.plants.factory import make_study_plant
    from aero_pin.sim.loop import LoopTiming, run_closed_loop
    from aero_pin.sim.runner import make_law, run

    try:
        if variant is None:
            return run(spec, robot).result, "ok"
        scenario, seeds = spec.scenario, list(spec.seeds)
        plant = make_study_plant(variant, scenario, seeds, robot)
        controller, observer = spec.make_controller(), spec.make_observer()
        law = make_law(plant, controller, scenario.timing)
        x0, v0 = scenario.initial_state(len(seeds))
        metadata = {
            "scenario": scenario.name,
            "plant": variant,
            "label": spec.label,
            "robot": robot.name,
            "seeds": seeds,
        }
        result = run_closed_loop(
            plant,
            law,
            observer,
            x0,
            v0,
            scenario.target(len(seeds)),
            LoopTiming.of(spec.timing, spec.log_every),
            metadata,
        )
        return result, "ok"
    except SimulationDiverged as exc:
        return exc.partial, str(exc)


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else math.nan


def run_errors(result, from_s: float | None = None) -> dict[str, Any]:
    """Errors of batch member 0 against its set-point, over the run or from ``from_s`` on.

    Position error: the norm of the (x, y, z) error [m]; attitude error: the norm of the
    (roll, pitch, yaw) error [rad]; tilt: of (roll, pitch); yaw: |yaw error|.
    """
    t = result.t_s
    keep = t >= from_s if from_s is not None else np.ones(t.shape, dtype=bool)
    e = result.x[keep, 0, :] - result.target[0]
    pos = np.linalg.norm(e[:, :3], axis=1)
    att = np.linalg.norm(e[:, 3:], axis=1)
    tilt = np.linalg.norm(e[:, 3:5], axis=1)
    out = {
        "complete": bool(result.complete),
        "peak_position_error_m": _finite(pos.max()) if pos.size else None,
        "rms_position_error_m": _finite(_rms(pos)),
        "final_position_error_m": _finite(pos[-1]) if pos.size else None,
        "peak_attitude_error_rad": _finite(att.max()) if att.size else None,
        "rms_attitude_error_rad": _finite(_rms(att)),
        "peak_tilt_rad": _finite(tilt.max()) if tilt.size else None,
        "peak_yaw_error_rad": _finite(np.abs(e[:, 5]).max()) if e.size else None,
    }
    if "rotor_thrust_n" in result.extra:
        pinned = _at_limit(result)[keep].any(axis=1)
        out["rotor_saturated_fraction"] = float(np.mean(pinned)) if pinned.size else None
    return out


def _at_limit(result) -> np.ndarray:
    """(n, 6): rotor at a thrust limit, among rotors with effectiveness > 0."""
    thrust = result.extra["rotor_thrust_n"][:, 0, :]
    spec = result.spec
    if spec is not None:
        robot = _ROBOTS.get(spec.robot.sha256) or _robot(spec)
        low, high = robot.thrust_limits_n
    else:
        low, high = np.zeros(6), np.full(6, np.inf)
    working = result.extra.get("rotor_effectiveness")
    working = np.ones_like(thrust, dtype=bool) if working is None else working[:, 0, :] > 0
    pinned = (thrust <= low + SATURATION_MARGIN_N) | (thrust >= high - SATURATION_MARGIN_N)
    return pinned & working


def _longest_run(flags: np.ndarray) -> int:
    """Length of the longest run of True in ``flags``."""
    best = count = 0
    for f in flags.tolist():
        count = count + 1 if f else 0
        best = max(best, count)
    return best


def open_loop_errors(robot: AerialRobot, scenario, is_base: bool, margin_s: float) -> dict:
    """The lumped structure against the exact wrench, airframe held level and still, along
    the scenario's arm motion (the coupling study's fixed case,
    :func:`~aero_pin.coupling.study.run_coupling_study`, at the scenario's step).

    ``pitch_moment_*``: the exact pitch moment the arm-ignored model misses (the unmodelled
    ty); ``force_peak_n``: the largest unmodelled force (any pitch-only term misses it);
    ``com_shift_*``: how far the system CoM moves in the body frame; at the base point,
    ``paper_dtau_pitch_rms_error_n_m``: the RMS error of the paper's d_tau (paper reading,
    ``Iyy d_tau``) against the exact pitch moment.
    """
    motion, dt = scenario.arm_motion, scenario.dt_s
    t0, t1 = motion.start_s - margin_s, motion.start_s + motion.duration_s + margin_s
    n = int(round((t1 - t0) / dt)) + 1
    t = t0 + dt * np.arange(n)
    q_arm, v_arm, a_arm = motion(t)
    nv = robot.model.nv
    states = []
    for qa, va, aa in zip(q_arm, v_arm, a_arm, strict=True):
        v, a = np.zeros(nv), np.zeros(nv)
        v[robot.arm_v_idx], a[robot.arm_v_idx] = va, aa
        states.append((robot.configuration(q_arm_rad=qa), v, a))
    trace = _trace(robot, *zip(*states, strict=True))
    unmod = trace.unmodelled
    ty = AXES.index("ty")
    data = robot.model.createData()
    coms = np.array([pin.centerOfMass(robot.model, data, s[0]).copy() for s in states])
    shift = np.max(np.abs(coms - coms[0]), axis=0)
    out = {
        "arm_mass_fraction": robot.arm_mass_kg / robot.total_mass_kg,
        "pitch_moment_peak_n_m": float(np.max(np.abs(unmod[:, ty]))),
        "pitch_moment_rms_n_m": _rms(unmod[:, ty]),
        "pitch_moment_range_n_m": float(np.ptp(trace.exact[:, ty])),
        "force_peak_n": float(np.max(np.abs(unmod[:, :3]))),
        "force_rms_n": float(np.max([_rms(unmod[:, i]) for i in range(3)])),
        "com_shift_x_m": float(shift[0]),
        "com_shift_z_m": float(shift[2]),
        "paper_dtau_pitch_rms_error_n_m": None,
    }
    if is_base and scenario.arm_term is not None:
        lumped: LumpedTerm = lumped_term_of(scenario)
        iyy = float(robot.airframe_inertia_kg_m2[1, 1])
        out["paper_dtau_pitch_rms_error_n_m"] = _rms(iyy * lumped(t) - unmod[:, ty])
    return out


def _validity(truth: dict, lumped: dict, options: Mapping[str, Any]) -> dict:
    """Gaps (lumped minus truth) and whether the lumped peak errors are within tolerance.

    A run that diverged (left the flight envelope) is an outcome: where the truth diverged
    the lumped plant is valid if it diverged too (no ratio); where only the lumped plant
    diverged it is not valid.
    """
    out = {}
    ratios = []
    for what, tol in (("position", "position_tolerance_m"), ("attitude", "attitude_tolerance_rad")):
        unit = "m" if what == "position" else "rad"
        for stat in ("peak", "rms"):
            column = f"{stat}_{what}_error_{unit}"
            a, b = lumped.get(column), truth.get(column)
            out[f"gap_{stat}_{what}_{unit}"] = None if a is None or b is None else a - b
        a, b = lumped.get(f"peak_{what}_error_{unit}"), truth.get(f"peak_{what}_error_{unit}")
        if a is None or b is None:
            ratios.append(math.inf)
        else:
            allowed = max(options["relative_tolerance"] * b, options[tol])
            ratios.append(abs(a - b) / allowed)
    ratio = max(ratios)
    if not (truth["complete"] and lumped["complete"]):
        out["validity_ratio"] = None
        out["valid"] = not truth["complete"] and not lumped["complete"]
        return out
    out["validity_ratio"] = _finite(ratio)
    out["valid"] = bool(ratio <= 1.0)
    return out


def survival(result, onset_s: float, options: Mapping[str, Any]) -> dict:
    """Did the vehicle survive the fault? Stated envelope, from the onset to the end:

    the run completes; position error <= ``position_limit_m``; tilt (roll, pitch) <=
    ``tilt_limit_rad``; yaw error <= ``yaw_limit_rad``; no working rotor (effectiveness > 0)
    at a thrust limit for longer than ``pinned_limit_s`` at a stretch. Also: the recovery time
    (from the onset until position and tilt are back within ``recovery_position_m`` /
    ``recovery_tilt_rad`` for good; None if not by the end) and the final yaw rate.
    """
    errors = run_errors(result, onset_s)
    t = result.t_s
    after = t >= onset_s
    dt_log = float(t[1] - t[0]) if t.size > 1 else 0.0
    pinned = _at_limit(result)[after].any(axis=1) if "rotor_thrust_n" in result.extra else None
    longest = 0.0 if pinned is None else _longest_run(pinned) * dt_log
    reasons = []
    if not result.complete:
        reasons.append(result.status)
    checks = (
        ("peak_position_error_m", "position_limit_m", "position error", "m"),
        ("peak_tilt_rad", "tilt_limit_rad", "tilt", "rad"),
        ("peak_yaw_error_rad", "yaw_limit_rad", "yaw error", "rad"),
    )
    for metric, limit, what, unit in checks:
        value = errors[metric]
        if value is None or value > options[limit]:
            shown = "not finite" if value is None else f"{value:.3g} {unit}"
            reasons.append(f"{what} {shown} > {options[limit]:g} {unit}")
    if longest > options["pinned_limit_s"]:
        reasons.append(
            f"a rotor at a thrust limit for {longest:.3g} s > {options['pinned_limit_s']:g} s"
        )
    e = result.x[after, 0, :] - result.target[0]
    outside = (np.linalg.norm(e[:, :3], axis=1) > options["recovery_position_m"]) | (
        np.linalg.norm(e[:, 3:5], axis=1) > options["recovery_tilt_rad"]
    )
    if not result.complete or (outside.size and outside[-1]):
        recovery = None
    elif not outside.any():
        recovery = 0.0
    else:
        last = int(np.flatnonzero(outside)[-1])
        recovery = float(t[after][last + 1] - onset_s)
    psi_rate = result.v[after, 0, 5]
    tail = max(1, int(round(0.5 / dt_log))) if dt_log else 1
    return {
        "survived": not reasons,
        "reason": "; ".join(reasons) or None,
        **{
            k: errors[k]
            for k in (
                "complete",
                "peak_position_error_m",
                "peak_tilt_rad",
                "peak_yaw_error_rad",
                "final_position_error_m",
            )
        },
        "recovery_time_s": recovery,
        "final_yaw_rate_rad_s": _finite(float(np.mean(np.abs(psi_rate[-tail:]))))
        if psi_rate.size
        else None,
        "longest_pinned_s": longest,
        "status": result.status,
    }


def _onset(task: PointTask, scenario) -> float | None:
    """The fault's onset: ``fault.onset_s`` (also when its loss is 0 and nothing changes)."""
    if task.onset_s is not None:
        return task.onset_s
    later = [t for times in scenario.fault_schedule.change_times() for t in times if t > 0]
    return min(later) if later else None


def _measure(task: PointTask) -> dict[str, Any]:
    """The point's metrics, flat: ``{column: value}``."""
    metrics: dict[str, Any] = {}
    results: dict[tuple[str, str], tuple[Any, RunSpec]] = {}
    failures = []
    for entry in task.runs:
        spec = RunSpec.from_toml(entry.spec_toml, f"point {task.key}")
        result, status = run_entry(spec, entry.variant, _robot(spec))
        if result.spec is None:
            result = dataclasses.replace(result, spec=spec)
        results[(entry.pair, entry.label)] = (result, spec)
        if status != "ok" and task.kind == "runs":
            failures.append(f"{entry.label} ({entry.pair}): {status}")
    if failures:
        raise PointFailed("; ".join(failures))
    if task.kind == "runs":
        for (pair, label), (result, _) in results.items():
            for name, value in run_errors(result).items():
                metrics[f"{pair_label(pair)}.{label}.{name}"] = value
        return metrics
    if task.kind == "fault-envelope":
        for (pair, _), (result, spec) in results.items():
            onset = _onset(task, spec.scenario)
            if onset is None:
                raise ConfigError("a fault-envelope point needs fault.onset_s")
            for name, value in survival(result, onset, task.study).items():
                metrics[f"{pair_label(pair)}.{name}"] = value
        return metrics
    # validity-map
    first_spec = next(iter(results.values()))[1]
    open_loop = open_loop_errors(
        _robot(first_spec), first_spec.scenario, task.is_base, task.study["open_loop_margin_s"]
    )
    metrics |= {f"ol.{name}": value for name, value in open_loop.items()}
    pairs = list(dict.fromkeys(pair for pair, _ in results))
    start = first_spec.scenario.arm_motion.start_s
    for pair in pairs:
        prefix = pair_label(pair)
        truth = run_errors(results[(pair, TRUTH)][0], start)
        for name, value in truth.items():
            metrics[f"{prefix}.{TRUTH}.{name}"] = value
        for label in LUMPED_LABELS:
            if (pair, label) not in results:
                for name in ("valid", "validity_ratio"):
                    metrics[f"{prefix}.{label}.{name}"] = None
                continue
            lumped = run_errors(results[(pair, label)][0], start)
            for name, value in lumped.items():
                metrics[f"{prefix}.{label}.{name}"] = value
            for name, value in _validity(truth, lumped, task.study).items():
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


def plan_points(sweep: SweepSpec, points: Sequence[Point]):
    """``[(point, task or None, key, reason)]``: a point whose values make no run spec gets no
    task and the reason (it is recorded as failed, the sweep goes on)."""
    study_options(sweep)
    out = []
    for point in points:
        try:
            task = plan_point(sweep, point)
            out.append((point, task, task.key, None))
        except ConfigError as exc:
            out.append((point, None, invalid_point_key(sweep, point), str(exc)))
    return out
