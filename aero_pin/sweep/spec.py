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

The document is read by :mod:`aero_pin.sweep.reader`; a parsed spec's points become run
specs in :mod:`aero_pin.sweep.point_specs`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aero_pin.exceptions import ConfigError
from aero_pin.limits import MAX_SWEEP_POINTS, require_at_most
from aero_pin.params import ArmParams, VehicleParams
from aero_pin.robot.source import SHIPPED_ROBOTS, RobotSource
from aero_pin.scenarios import Scenario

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
