"""The sweep spec: a base run, axes over any of its values by dotted name, and how to sample.

A sweep spec is a TOML document::

    format = "aero_pin.sweep/1"
    name = "my-sweep"
    description = "..."
    kind = "runs"                 # what a point computes: runs | validity-map | fault-envelope
    seed = 0                      # the sweep's seed: random samples, derived noise seeds

    [base]
    scenario = "paper-exp1"       # a shipped scenario or a TOML path (relative to this file)
    robot = "default"             # default | borinot | a URDF path (its sidecar beside it)
    plants = ["multibody"]        # kind "runs"; fault-envelope flies one (default multibody)
    pairs = ["nftsmc + fto", "smc + none"]   # every point runs each pair
    log_every = 10                # keep every n-th sample of each run
    noise_seeds = "scenario"      # or "derived": one seed per point from the sweep seed

    [set]                         # fixed values of every point, by dotted name
    "scenario.noise.bound" = 0.0

    [study]                       # options of the kind (see aero_pin.sweep.points)
    settle_s = 2.0

    [[axes]]                      # one table per axis
    name = "robot.arm.tip_mass_kg"
    values = [0.08, 0.16, 0.32]   # a grid axis, or for random sampling a choice
    # low = 0.05, high = 0.5      # random sampling only: uniform on [low, high]
    # also = ["..."]              # names that take the axis's value too (one axis, tied)

    [sampling]
    kind = "grid"                 # the full product of the axes' values (first axis slowest)
    # kind = "random", n = 20     # n points, drawn from the sweep seed

Dotted names (:data:`NAME_HELP`): ``robot.<field>`` and ``robot.arm.<field>`` of
:class:`~aero_pin.params.VehicleParams` / :class:`~aero_pin.params.ArmParams` (the robot is
generated from them; the base robot must be ``default``), ``robot.arm.mass_kg`` and
``robot.arm.mass_fraction`` (the arm's mass, or its fraction of the total, split between
the elbow and the tip as in the base arm), ``scenario.<key>[.<key>|.<index>]`` (any value of
the scenario document, :func:`~aero_pin.scenarios.document.scenario_document`), ``fault.rotors``
/ ``fault.loss_fraction`` / ``fault.onset_s`` (a step loss of effectiveness on the given
rotors, acting on rotors), ``controller.options.<key>...`` / ``observer.options.<key>...``
(gains and options), ``pair`` (one ``"controller + observer"``), ``plant`` (kind ``runs``),
``allocation`` (the cascade's: ``pinv`` or ``fault-aware``) and ``fault_detection_delay_s``
(the run spec's, :class:`~aero_pin.sim.spec.RunSpec`), ``seed`` (the noise seed) and
``log_every``.

A parsed spec's points become run specs in :mod:`aero_pin.sweep.point_specs`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from aero_pin.control.allocation import check_allocation
from aero_pin.exceptions import ConfigError
from aero_pin.io import load_toml, read_text
from aero_pin.limits import MAX_SWEEP_POINTS, require_at_most
from aero_pin.params import ArmParams, VehicleParams
from aero_pin.robot.source import SHIPPED_ROBOTS, RobotSource, resolve_robot
from aero_pin.scenarios import Scenario, load_scenario, parse_scenario
from aero_pin.scenarios.loader import TABLE_KEYS as SCENARIO_TABLE_KEYS
from aero_pin.scenarios.loader import TOP_KEYS as SCENARIO_TOP_KEYS
from aero_pin.sim.spec import controller_spec, observer_spec

SWEEP_FORMAT = "aero_pin.sweep/1"
KINDS = ("runs", "validity-map", "fault-envelope")
NAME_HELP = (
    "robot.<field>, robot.arm.<field>, robot.arm.mass_kg, robot.arm.mass_fraction, "
    "scenario.<key>..., fault.rotors, fault.loss_fraction, fault.onset_s, "
    "controller.options.<key>..., observer.options.<key>..., pair, plant, allocation, "
    "fault_detection_delay_s, seed, log_every"
)
RUN_NAMES = ("pair", "plant", "allocation", "fault_detection_delay_s", "seed", "log_every")
"""The names of a run's own choices (not of its scenario, robot or parts' options)."""
FAULT_NAMES = ("fault.rotors", "fault.loss_fraction", "fault.onset_s")
SEED_LIMIT = 2**31
_TOP_KEYS = (
    "format",
    "name",
    "description",
    "kind",
    "seed",
    "base",
    "set",
    "study",
    "axes",
    "sampling",
)
_BASE_KEYS = ("scenario", "robot", "plants", "pairs", "log_every", "noise_seeds")


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys and no spaces: the text a digest is taken of."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def digest(obj: Any) -> str:
    """SHA-256 (hex) of :func:`canonical_json` of ``obj``."""
    return hashlib.sha256(canonical_json(obj).encode("utf-8")).hexdigest()


def parse_pair(text: Any, where: str) -> tuple[str, str]:
    """``"nftsmc + fto"`` -> ``("nftsmc", "fto")``."""
    if isinstance(text, list | tuple) and len(text) == 2 and all(isinstance(t, str) for t in text):
        return text[0], text[1]
    if not isinstance(text, str) or text.count("+") != 1:
        raise ConfigError(f'{where}: pair {text!r}: write it as "controller + observer"')
    controller, observer = (part.strip() for part in text.split("+"))
    return controller, observer


def pair_text(pair: tuple[str, str]) -> str:
    """``("nftsmc", "fto")`` -> ``"nftsmc + fto"``."""
    return f"{pair[0]} + {pair[1]}"


@dataclass(frozen=True)
class Axis:
    """One axis: a dotted name and its values (grid / choice) or a uniform range.

    ``each_rotor``: the ``fault.rotors`` axis given as ``values = "each"``, every rotor of
    the sweep's robot (:meth:`SweepSpec.axis_values`), so it follows the robot it flies.
    """

    name: str
    values: tuple[Any, ...] = ()
    low: float | None = None
    high: float | None = None
    each_rotor: bool = False
    also: tuple[str, ...] = ()
    """Dotted names set to the axis's value too: one axis over tied values (a rotor time
    constant up and down alike); the table shows the axis's own name."""


@dataclass(frozen=True)
class Point:
    """One point of a sweep: its index in the expansion and its axis values."""

    index: int
    values: Mapping[str, Any]


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep spec (see the module docstring for the TOML layout).

    Attributes:
        name, description, kind, seed: as the document gives them.
        scenario: the base scenario (before ``[set]`` and the axes).
        robot: the base robot's record.
        plants: plants of kind ``runs``.
        pairs: (controller, observer) pairs every point runs.
        log_every: sample decimation of every run.
        noise_seeds: ``"scenario"`` or ``"derived"``.
        fixed: the ``[set]`` values by dotted name.
        study: the kind's options.
        axes: the axes, in order.
        sampling: ``"grid"`` or ``"random"``; n_random: the number of random points.
        source: where the spec came from (for messages).
        text: the document's text.
    """

    name: str
    kind: str
    scenario: Scenario
    robot: RobotSource
    pairs: tuple[tuple[str, str], ...]
    axes: tuple[Axis, ...]
    description: str = ""
    seed: int = 0
    plants: tuple[str, ...] = ("multibody",)
    log_every: int = 10
    noise_seeds: str = "scenario"
    fixed: Mapping[str, Any] = field(default_factory=dict)
    study: Mapping[str, Any] = field(default_factory=dict)
    sampling: str = "grid"
    n_random: int = 0
    source: str = "<sweep spec>"
    text: str = ""
    max_points: int = MAX_SWEEP_POINTS

    # -- expansion ---------------------------------------------------------------------------

    @property
    def n_points(self) -> int:
        """How many points :meth:`points` expands to (counted, not expanded)."""
        if self.sampling == "grid":
            return math.prod(len(self.axis_values(a)) for a in self.axes)
        return self.n_random

    def require_size(self) -> None:
        """Refuse a sweep of more than :attr:`max_points` points (counted, not expanded).

        Raises:
            LimitExceeded: naming the count and the limit.
        """
        require_at_most(
            self.n_points,
            self.max_points,
            f"{self.source}: the sweep's points",
            raise_with="--max-points N raises it",
        )

    def points(self) -> list[Point]:
        """Every point, in a fixed order (grid: first axis slowest; random: draw order).

        Raises:
            LimitExceeded: more than :attr:`max_points` points (checked before expanding).
        """
        self.require_size()
        names = [a.name for a in self.axes]
        values_of = {a.name: self.axis_values(a) for a in self.axes}
        if self.sampling == "grid":
            combos = itertools.product(*(values_of[a.name] for a in self.axes))
            return [Point(i, dict(zip(names, c, strict=True))) for i, c in enumerate(combos)]
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, 0x5EED]))
        out = []
        for i in range(self.n_random):
            values = {}
            for axis in self.axes:
                choices = values_of[axis.name]
                if choices:
                    values[axis.name] = choices[int(rng.integers(len(choices)))]
                elif axis.low is not None and axis.high is not None:
                    values[axis.name] = float(rng.uniform(axis.low, axis.high))
                else:
                    raise ConfigError(f"sweep axis {axis.name!r} has neither values nor a range")
            out.append(Point(i, values))
        return out

    def axis_values(self, axis: Axis) -> tuple[Any, ...]:
        """The values of ``axis`` (``each_rotor``: rotors 1 to n of :attr:`robot`)."""
        if axis.each_rotor:
            return tuple(range(1, self.robot.n_rotors + 1))
        return axis.values

    def point_values(self, point: Point) -> dict[str, Any]:
        """The fixed values overlaid with the point's axis values (and the names each axis
        ties to its value, :attr:`Axis.also`)."""
        tied = {
            name: point.values[axis.name]
            for axis in self.axes
            if axis.name in point.values
            for name in axis.also
        }
        return {**self.fixed, **point.values, **tied}

    def derived_seed(self, point: Point) -> int:
        """The point's noise seed when ``noise_seeds = "derived"``: from the sweep seed and
        the point's values, never from time or order."""
        text = canonical_json({"seed": self.seed, "values": dict(point.values)})
        return int(hashlib.sha256(text.encode()).hexdigest()[:8], 16) % SEED_LIMIT

    def identity(self) -> dict:
        """What decides the sweep's numbers apart from its points (hashed into the folder's
        digest with the points' keys)."""
        return {"format": SWEEP_FORMAT, "kind": self.kind, "study": dict(self.study)}

    def flying(self, robot: RobotSource) -> SweepSpec:
        """This sweep on ``robot`` instead of its base robot, its :attr:`text` saying so: the
        ``[base] robot`` entry names a shipped robot by name, any other by the files
        :data:`ROBOT_FILES` that the sweep folder then holds (:meth:`robot_files`), so that
        the folder's ``sweep.toml`` reruns this very robot.

        Raises:
            ConfigError: the text has no ``[base]`` table the entry can be set in.
        """
        shipped = robot.origin in SHIPPED_ROBOTS
        entry = f'"{robot.origin}"' if shipped else _files_entry()
        text = _with_base_robot(self.text, entry, self.source) if self.text else ""
        return dataclasses.replace(self, robot=robot, text=text)

    def robot_files(self) -> dict[str, str]:
        """The files (name -> text) the sweep folder holds beside ``sweep.toml`` for the
        robot its text names by files (none for a shipped robot)."""
        if self.robot.origin in SHIPPED_ROBOTS:
            return {}
        urdf, rotors = ROBOT_FILES
        return {urdf: self.robot.urdf_xml, rotors: self.robot.sidecar_toml}


ROBOT_FILES = ("robot.urdf", "robot.rotors.toml")
"""The robot's URDF and sidecar in a sweep folder whose robot is not a shipped one."""


def _files_entry() -> str:
    urdf, rotors = ROBOT_FILES
    return f'{{ urdf = "{urdf}", rotors = "{rotors}" }}'


def _with_base_robot(text: str, entry: str, source: str) -> str:
    """``text`` with its ``[base]`` table's ``robot`` set to the TOML value ``entry``."""
    lines = text.splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.strip() == "[base]")
    except StopIteration:
        raise ConfigError(f"{source}: no [base] table to record the robot in") from None
    end = next(
        (i for i in range(start + 1, len(lines)) if lines[i].lstrip().startswith("[")),
        len(lines),
    )
    at = next((i for i in range(start + 1, end) if re.match(r"\s*robot\s*=", lines[i])), None)
    if at is None:
        lines.insert(start + 1, f"robot = {entry}")
    else:
        lines[at] = f"robot = {entry}"
    out = "\n".join(lines) + "\n"
    if tomllib.loads(out).get("base", {}).get("robot") is None:
        raise ConfigError(f"{source}: could not record the robot in its [base] table")
    return out


# -- names and values ----------------------------------------------------------------------


def rotor_list(value: Any, where: str, n_rotors: int | None = None) -> tuple[int, ...]:
    """``fault.rotors``: one rotor number (1 to the robot's ``n_rotors``) or a list of them."""
    rotors = value if isinstance(value, list | tuple) else [value]
    top = n_rotors if n_rotors is not None else math.inf
    if not rotors or not all(
        isinstance(r, int) and not isinstance(r, bool) and 1 <= r <= top for r in rotors
    ):
        allowed = f"1 to {n_rotors} (the robot's rotors)" if n_rotors is not None else ">= 1"
        raise ConfigError(f"{where}: fault.rotors = {value!r}: give rotor numbers {allowed}")
    return tuple(sorted(set(rotors)))


def rotors_text(value: Any) -> str:
    """``[1, 2]`` -> ``"1+2"`` (how a rotor set reads in the table)."""
    return "+".join(str(r) for r in rotor_list(value, "fault.rotors"))


ROBOT_NAMES = (
    *(f"robot.{n}" for n in VehicleParams.__dataclass_fields__ if n != "arm"),
    *(f"robot.arm.{n}" for n in ArmParams.__dataclass_fields__),
    "robot.arm.mass_kg",
    "robot.arm.mass_fraction",
)
"""The ``robot.*`` names (the generated hexarotor's parameters)."""


def check_names(values: Mapping[str, Any], where: str) -> None:
    """Refuse a dotted name that is none of :data:`NAME_HELP`'s."""
    known = ("scenario.", "controller.options.", "observer.options.")
    for name in values:
        if name.split(".")[:3] in (
            ["controller", "options", "class"],
            ["observer", "options", "class"],
        ):
            raise ConfigError(
                f"{where}: {name!r} would name code to import; a sweep runs the built-in "
                "controllers and observers only (docs/trust.md)"
            )
        if name.startswith("robot.") and name not in ROBOT_NAMES:
            raise ConfigError(
                f"{where}: unknown name {name!r}; robot names: {', '.join(ROBOT_NAMES)}"
            )
        if not (
            name.startswith(known)
            or name in ROBOT_NAMES
            or name in FAULT_NAMES
            or name in RUN_NAMES
        ):
            raise ConfigError(f"{where}: unknown name {name!r}; valid names: {NAME_HELP}")


# -- reading -------------------------------------------------------------------------------


def _fail(source: str, message: str) -> NoReturn:
    raise ConfigError(f"{source}: {message}")


def _check_keys(source: str, table: Mapping, allowed: Sequence[str], where: str) -> None:
    for key in table:
        if key not in allowed:
            _fail(source, f"unknown key {key!r} in {where}; allowed keys: {', '.join(allowed)}")


def _base_robot(value: Any, folder: Path | None, source: str) -> RobotSource:
    if value is None or value == "default":
        return RobotSource.of(resolve_robot("default"))
    if isinstance(value, str) and value in SHIPPED_ROBOTS:
        return RobotSource.of(resolve_robot(value))
    if isinstance(value, str):
        path = Path(value)
        if folder is not None and not path.is_absolute():
            path = folder / path
        return RobotSource.of(resolve_robot(urdf=path))
    if isinstance(value, Mapping) and "urdf" in value:
        _check_keys(source, value, ("urdf", "rotors"), "[base.robot]")
        paths: list[Path | None] = []
        for key in ("urdf", "rotors"):
            if key in value:
                path = Path(value[key])
                paths.append(
                    folder / path if folder is not None and not path.is_absolute() else path
                )
            else:
                paths.append(None)
        return RobotSource.of(resolve_robot(urdf=paths[0], rotors=paths[1]))
    _fail(source, f"[base] robot = {value!r}: give default, borinot or a URDF path")


def _base_scenario(value: Any, folder: Path | None, source: str) -> Scenario:
    if isinstance(value, Mapping):
        return parse_scenario(dict(value), f"{source} [base.scenario]", "sweep-base")
    if not isinstance(value, str):
        _fail(source, f"[base] scenario = {value!r}: give a scenario name or a TOML path")
    path = Path(value)
    if folder is not None and path.suffix == ".toml" and not path.is_absolute():
        return load_scenario(folder / path)
    return load_scenario(value)


EACH_ROTOR = "each"
"""``values = "each"`` on the ``fault.rotors`` axis: every rotor of the base robot, 1 to n."""


def _axis(source: str, i: int, table: Any, sampling: str) -> Axis:
    where = f"[[axes]] entry {i + 1}"
    if not isinstance(table, Mapping):
        _fail(source, f"{where} must be a table")
    _check_keys(source, table, ("name", "values", "low", "high", "also"), where)
    name = table.get("name")
    if not isinstance(name, str) or not name:
        _fail(source, f"{where} needs a string 'name'")
    also = table.get("also", [])
    if not (isinstance(also, list) and all(isinstance(a, str) and a for a in also)):
        _fail(source, f"{where} ({name}): also must be a list of dotted names")
    if name in also or len(set(also)) != len(also):
        _fail(source, f"{where} ({name}): also = {also!r} repeats a name")
    tied = tuple(also)
    if tied and name in FAULT_NAMES + ("pair", "plant", "seed", "log_every"):
        _fail(source, f"{where} ({name}): also ties scenario, robot and option values only")
    values = table.get("values")
    low, high = table.get("low"), table.get("high")
    if name == "fault.rotors" and values == EACH_ROTOR:
        if low is not None or high is not None:
            _fail(source, f"{where} ({name}): give values or low/high, not both")
        return Axis(name, each_rotor=True)
    if values is not None:
        if low is not None or high is not None:
            _fail(source, f"{where} ({name}): give values or low/high, not both")
        if not isinstance(values, list) or not values:
            _fail(
                source,
                f"{where} ({name}): values must be a non-empty list (or {EACH_ROTOR!r} on "
                "fault.rotors)",
            )
        return Axis(name, tuple(values), also=tied)
    if sampling == "grid":
        _fail(source, f"{where} ({name}): a grid axis needs a list of values")
    if (
        not isinstance(low, int | float)
        or not isinstance(high, int | float)
        or isinstance(low, bool)
        or isinstance(high, bool)
        or not (math.isfinite(low) and math.isfinite(high) and low < high)
    ):
        _fail(source, f"{where} ({name}): random sampling needs numbers low < high")
    return Axis(name, (), float(low), float(high), also=tied)


def parse_sweep(
    doc: Mapping[str, Any],
    source: str = "<sweep spec>",
    folder: Path | None = None,
    text: str = "",
    max_points: int = MAX_SWEEP_POINTS,
) -> SweepSpec:
    """A :class:`SweepSpec` from a parsed document (paths relative to ``folder``).

    Args:
        max_points: the most points it may expand to (:data:`MAX_SWEEP_POINTS`).

    Raises:
        ConfigError: an unknown key, a wrong type or value, a value that is not finite
            (``nan``, ``inf``), naming ``source``; LimitExceeded: more than ``max_points``
            points.
    """
    _check_keys(source, doc, _TOP_KEYS, "the top-level table")
    _require_finite(doc, source)
    if doc.get("format", SWEEP_FORMAT) != SWEEP_FORMAT:
        _fail(source, f"format {doc.get('format')!r}; this version reads {SWEEP_FORMAT!r}")
    name = doc.get("name", Path(source).stem)
    kind = doc.get("kind", "runs")
    if kind not in KINDS:
        _fail(source, f"kind = {kind!r}; valid kinds: {', '.join(KINDS)}")
    seed = doc.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        _fail(source, f"seed = {seed!r}: need an integer >= 0")
    base = doc.get("base", {})
    if not isinstance(base, Mapping):
        _fail(source, "[base] must be a table")
    _check_keys(source, base, _BASE_KEYS, "[base]")
    scenario = _base_scenario(base.get("scenario", "paper-exp1"), folder, source)
    robot = _base_robot(base.get("robot", "default"), folder, source)
    plants = base.get("plants", ["multibody"])
    if not (isinstance(plants, list) and plants and all(isinstance(p, str) for p in plants)):
        _fail(source, "[base] plants must be a non-empty list of plant names")
    if kind == "fault-envelope" and (len(plants) != 1 or plants[0] == "paper"):
        _fail(
            source,
            f"[base] plants = {plants!r}: a fault envelope flies one rotorcraft plant "
            '(default ["multibody"]; "vehicle" for the vehicle\'s effects)',
        )
    pairs = base.get("pairs", ["nftsmc + fto"])
    if not isinstance(pairs, list) or not pairs:
        _fail(source, '[base] pairs must be a non-empty list of "controller + observer"')
    pairs = tuple(parse_pair(p, f"{source} [base]") for p in pairs)
    log_every = base.get("log_every", 10)
    if isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 1:
        _fail(source, f"[base] log_every = {log_every!r}: need an integer >= 1")
    noise_seeds = base.get("noise_seeds", "scenario")
    if noise_seeds not in ("scenario", "derived"):
        _fail(source, f"[base] noise_seeds = {noise_seeds!r}: 'scenario' or 'derived'")
    fixed = doc.get("set", {})
    study = doc.get("study", {})
    if not isinstance(fixed, Mapping) or not isinstance(study, Mapping):
        _fail(source, "[set] and [study] must be tables")
    sampling_table = doc.get("sampling", {"kind": "grid"})
    if not isinstance(sampling_table, Mapping):
        _fail(source, "[sampling] must be a table")
    _check_keys(source, sampling_table, ("kind", "n"), "[sampling]")
    sampling = sampling_table.get("kind", "grid")
    if sampling not in ("grid", "random"):
        _fail(source, f"[sampling] kind = {sampling!r}: 'grid' or 'random'")
    n_random = sampling_table.get("n", 0)
    if sampling == "random" and (
        isinstance(n_random, bool) or not isinstance(n_random, int) or n_random < 1
    ):
        _fail(source, f"[sampling] n = {n_random!r}: random sampling needs an integer n >= 1")
    axes_doc = doc.get("axes", [])
    if not isinstance(axes_doc, list):
        _fail(source, "axes must be [[axes]] tables")
    axes = tuple(_axis(source, i, a, sampling) for i, a in enumerate(axes_doc))
    names = [a.name for a in axes]
    tied_names = [n for a in axes for n in a.also]
    if len(set(names + tied_names)) != len(names) + len(tied_names):
        _fail(source, f"an axis (or a name an axis ties with also) is given twice: {names}")
    if set(tied_names) & set(fixed):
        _fail(source, f"{sorted(set(tied_names) & set(fixed))} both in [set] and an axis's also")
    check_names({**fixed, **{n: None for n in names + tied_names}}, source)
    spec = SweepSpec(
        name=str(name),
        kind=kind,
        scenario=scenario,
        robot=robot,
        pairs=pairs,
        axes=axes,
        description=str(doc.get("description", "")),
        seed=seed,
        plants=tuple(plants),
        log_every=log_every,
        noise_seeds=noise_seeds,
        fixed=dict(fixed),
        study=dict(study),
        sampling=sampling,
        n_random=int(n_random),
        source=source,
        text=text,
        max_points=max_points,
    )
    _require_known_names(spec)
    spec.require_size()  # before any work
    return spec


def _require_known_names(sweep: SweepSpec) -> None:
    """Refuse, before any point is planned, a dotted name that names no value: a scenario
    key its format does not have, an option no pair's controller or observer has (each
    would make every point fail)."""
    names = [*sweep.fixed, *(n for a in sweep.axes for n in (a.name, *a.also))]
    where = f"{sweep.source}: pair"
    pairs = set(sweep.pairs)
    if "pair" in sweep.fixed:
        pairs.add(parse_pair(sweep.fixed["pair"], where))
    for axis in sweep.axes:
        if axis.name == "pair":
            pairs |= {parse_pair(v, where) for v in axis.values}
    allocations = [sweep.fixed["allocation"]] if "allocation" in sweep.fixed else []
    for axis in sweep.axes:
        if axis.name == "allocation":
            allocations += list(axis.values)
    for allocation in allocations:
        try:
            check_allocation(allocation)
        except ConfigError as exc:
            _fail(sweep.source, str(exc))
    for name in names:
        parts = name.split(".")
        if parts[0] == "scenario" and len(parts) > 1:
            top = parts[1]
            if top not in SCENARIO_TOP_KEYS:
                _fail(
                    sweep.source,
                    f"{name!r}: a scenario has no key {top!r}; its keys: "
                    f"{', '.join(SCENARIO_TOP_KEYS)}",
                )
            allowed = SCENARIO_TABLE_KEYS.get(top)
            if allowed is not None and len(parts) > 2 and parts[2] not in allowed:
                _fail(
                    sweep.source,
                    f"{name!r}: a scenario's [{top}] has no key {parts[2]!r}; its keys: "
                    f"{', '.join(allowed)}",
                )
        for prefix, make in (
            ("controller.options.", controller_spec),
            ("observer.options.", observer_spec),
        ):
            if not name.startswith(prefix):
                continue
            path = name[len(prefix) :].split(".")
            for pair in sorted(pairs):
                part = pair[0] if prefix.startswith("controller") else pair[1]
                options: Any = dict(make(part).options)
                for key in path:
                    if isinstance(options, list) and key.isdigit() and int(key) < len(options):
                        options = options[int(key)]
                    elif isinstance(options, Mapping) and key in options:
                        options = options[key]
                    else:
                        _fail(
                            sweep.source,
                            f"{name!r}: {prefix.split('.')[0]} {part!r} has no option "
                            f"{'.'.join(path)!r}",
                        )


def _require_finite(doc: Any, source: str) -> None:
    """Refuse a float that is not finite anywhere in the document (TOML has ``nan`` and
    ``inf``; no sweep value means either, and a digest of one cannot be written)."""
    todo: list[tuple[Any, str]] = [(doc, "")]
    while todo:
        value, where = todo.pop()
        if isinstance(value, float) and not math.isfinite(value):
            _fail(source, f"{where or 'a value'} = {value!r}: need a finite number")
        if isinstance(value, Mapping):
            todo += [(v, f"{where}.{k}" if where else str(k)) for k, v in value.items()]
        elif isinstance(value, list):
            todo += [(v, f"{where}[{i}]") for i, v in enumerate(value)]


def shipped_studies() -> list[str]:
    """Names of the sweep specs shipped in ``aero_pin/sweep/studies/``."""
    folder = Path(__file__).resolve().parent / "studies"
    return sorted(p.stem for p in folder.glob("*.toml"))


def load_sweep(
    name_or_path: str | os.PathLike[str], max_points: int = MAX_SWEEP_POINTS
) -> SweepSpec:
    """A shipped study by name (:func:`shipped_studies`) or a sweep spec file, refused when
    it expands to more than ``max_points`` points.

    Raises:
        ConfigError: malformed TOML, an unknown key or value; ModelFileNotFoundError: no such
            file.
    """
    from aero_pin.exceptions import ModelFileNotFoundError, UnknownNameError

    studies = Path(__file__).resolve().parent / "studies"
    raw = os.fspath(name_or_path)
    if isinstance(name_or_path, str) and raw in shipped_studies():
        path = studies / f"{raw}.toml"
        source, folder = f"{raw}.toml", None
    else:
        path = Path(name_or_path)
        if not path.is_file():
            if os.sep not in raw and path.suffix == "":
                raise UnknownNameError(
                    f"unknown sweep {raw!r}; shipped: {', '.join(shipped_studies())} (or give "
                    "the path of a sweep spec .toml)"
                )
            raise ModelFileNotFoundError(f"sweep spec not found: {path}")
        source, folder = str(path), path.resolve().parent
    text = read_text(path, "sweep spec")
    return parse_sweep(load_toml(text, source), source, folder, text, max_points)
