"""The run spec: one frozen, validated description of a run, which travels into its result.

A :class:`RunSpec` holds the parsed scenario (every value, not a name), the plant, the
controller and observer with their options, the robot (the text of its URDF and sidecar,
hashed), the timing and the noise seeds. ``run_spec(...)`` builds one, ``RunSpec.run()``
simulates it, and :class:`~aero_pin.sim.result.SimResult` stores it as TOML text, so the
viewer, the metrics and the reports read what was run and never reload anything by name.

TOML layout (``spec.toml`` beside a result, or ``RunSpec.to_toml()``)::

    format = "aero_pin.run-spec/1"
    plant = "multibody"
    seeds = [0]
    log_every = 1
    feedforward = "none"
    allocation = "pinv"           # or "fault-aware" (aero_pin.control.allocation)
    fault_detection_delay_s = 0.1 # how late the fault-aware allocation learns rho

    [timing]              # derived from the scenario, stored for readers; checked on load
    duration_s = 20.0
    control_rate_hz = 1000.0
    dt_s = 0.001
    n_steps = 20000

    [controller]          # CLI name and every gain; a user's own: its import path and
                          # fields (aero_pin.sim.components), the same for an observer
    name = "nftsmc"
    [controller.options]
    ...

    [observer]
    name = "fto"
    [observer.options]
    ...

    [scenario]            # a scenario document (aero_pin.scenarios.loader's layout)
    ...

    [robot]               # absent for nothing: every plant records the robot it draws
    name = "aero_pin_hexarotor"
    origin = "default"
    sha256 = "..."
    urdf_xml = "..."
    sidecar_toml = "..."
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import tomli_w

from aero_pin.control import Controller
from aero_pin.control.allocation import check_allocation
from aero_pin.control.fault_detection import DEFAULT_FAULT_DETECTION_DELAY_S, detection_delay_steps
from aero_pin.control.feedforward import FEEDFORWARDS
from aero_pin.control.sizing import check_vehicle_margin, sized_controller
from aero_pin.control.vehicle_model import VehicleModel
from aero_pin.exceptions import ConfigError
from aero_pin.io import load_toml
from aero_pin.observers import Observer
from aero_pin.plants.factory import RUN_PLANTS
from aero_pin.registry import lookup
from aero_pin.robot.loader import AerialRobot
from aero_pin.robot.source import RobotSource, robot_from_source
from aero_pin.scenarios import Scenario, parse_scenario
from aero_pin.scenarios.document import scenario_document
from aero_pin.sim.components import (
    ComponentSpec,
    allowed_modules,
    build_controller,
    build_observer,
    controller_spec,
    observer_spec,
)
from aero_pin.timing import Timing

SPEC_FORMAT = "aero_pin.run-spec/1"
SPEC_KEYS = (
    "format",
    "plant",
    "seeds",
    "log_every",
    "feedforward",
    "allocation",
    "fault_detection_delay_s",
    "timing",
    "controller",
    "observer",
    "scenario",
    "robot",
)
"""The top-level keys of a run spec document (any other is refused)."""

PAPER_MODEL_NOTE = (
    "the paper plant is the paper's six-channel model with its Table 1 vehicle (m_T, Ixx, "
    "Iyy, Izz) whatever the robot; the robot is what the replay draws"
)
"""What a ``paper``-plant spec says of its robot (reports quote it)."""


@dataclass(frozen=True)
class RunSpec:
    """Everything that decides a run's numbers.

    Attributes:
        scenario: the parsed scenario (timing, initial state, set-points, faults, noise,
            arm term, arm motion); it must be one a scenario document writes exactly
            (:func:`~aero_pin.scenarios.document.scenario_document` refuses a part it cannot
            write as data, such as a user's subclass of a fault schedule).
        plant: one of :data:`~aero_pin.plants.factory.RUN_PLANTS` (the command line's
            :data:`~aero_pin.plants.factory.PLANT_NAMES` and the studies' plants).
        controller, observer: what runs, with every option.
        robot: the robot (rotorcraft plants fly it; the paper plant's replay draws it).
        seeds: noise seeds, one batch member each.
        log_every: keep every n-th sample.
        feedforward: ``none``, ``lumped`` (the paper's d_tau) or ``exact`` (the arm reaction
            Pinocchio predicts for the planned motion), see :mod:`aero_pin.control.feedforward`.
        allocation: the cascade's allocation, ``pinv`` (the paper's least-norm, blind to
            faults) or ``fault-aware`` (:mod:`aero_pin.control.allocation`; rotorcraft plants).
        fault_detection_delay_s: how late the ``fault-aware`` allocation learns the rotors'
            effectiveness [s], a whole number of control periods >= 0
            (:mod:`aero_pin.control.fault_detection`). It is the flight controller's, so it
            lives here beside ``allocation``, not in the scenario (what happens to the
            vehicle); ``pinv`` does not read it.
    """

    scenario: Scenario
    plant: str
    controller: ComponentSpec
    observer: ComponentSpec
    robot: RobotSource
    seeds: tuple[int, ...]
    log_every: int = 1
    feedforward: str = "none"
    allocation: str = "pinv"
    fault_detection_delay_s: float = DEFAULT_FAULT_DETECTION_DELAY_S

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, Scenario):
            raise ConfigError(f"RunSpec.scenario = {self.scenario!r} is not a Scenario")
        scenario_document(self.scenario)  # refuses a scenario part it cannot write as data
        lookup(RUN_PLANTS, self.plant, "plant")
        if not isinstance(self.robot, RobotSource):
            raise ConfigError(f"RunSpec.robot = {self.robot!r} is not a RobotSource")
        # the spec records the arm motion that runs: the scenario's, resolved to this robot's
        # arm (docs/design.md 2.3), or a ConfigError when the scenario asks for an exact fit
        resolved = self.scenario.for_arm(self.robot.n_arm, f"robot {self.robot.name!r}")
        object.__setattr__(self, "scenario", resolved)
        seeds = tuple(self.seeds)
        if not seeds or any(
            isinstance(s, bool) or not isinstance(s, int | np.integer) or s < 0 for s in seeds
        ):
            raise ConfigError(f"RunSpec.seeds = {self.seeds!r}: need one or more integers >= 0")
        object.__setattr__(self, "seeds", tuple(int(s) for s in seeds))
        if isinstance(self.log_every, bool) or not (
            isinstance(self.log_every, int) and self.log_every >= 1
        ):
            raise ConfigError(f"RunSpec.log_every = {self.log_every!r}: need an integer >= 1")
        lookup(FEEDFORWARDS, self.feedforward, "feed-forward")
        if self.feedforward == "exact" and self.plant == "paper":
            raise ConfigError(
                "feedforward = 'exact' needs a plant with an arm (rigid-lumped, rigid-exact, "
                "multibody); the paper plant's arm is its lumped term"
            )
        check_allocation(self.allocation)
        if self.allocation != "pinv" and self.plant == "paper":
            raise ConfigError(
                f"allocation = {self.allocation!r} needs a plant with rotors (rigid-lumped, "
                "rigid-exact, multibody, vehicle); the paper plant takes the six virtual inputs"
            )
        detection_delay_steps(self.fault_detection_delay_s, self.timing)
        object.__setattr__(self, "fault_detection_delay_s", float(self.fault_detection_delay_s))

    @property
    def timing(self) -> Timing:
        """The run's timing (from the scenario)."""
        return self.scenario.timing

    def __repr__(self) -> str:
        """One line: the title, the run length and rate, and the seeds (``to_toml()`` gives
        every value)."""
        timing = self.timing
        return (
            f"RunSpec({self.title}; {timing.duration_s:g} s at {1 / timing.dt_s:g} Hz, "
            f"seeds {list(self.seeds)})"
        )

    @property
    def label(self) -> str:
        """``"<controller> + <observer>"`` (``+ <kind> feed-forward`` when there is one), the
        one label format of a run everywhere."""
        return run_label(
            self.controller.name, self.observer.name, self.feedforward, self.allocation
        )

    @property
    def key(self) -> RunKey:
        """The run's key in a study (scenario, controller, observer)."""
        return RunKey(
            self.scenario.name, self.controller.name, self.observer.name, self.feedforward,
            self.allocation,
        )  # fmt: skip

    @property
    def title(self) -> str:
        """One line naming scenario, plant, controller, observer and robot."""
        return f"{self.scenario.name}, {self.plant} plant, {self.label}, robot {self.robot.name}"

    def make_controller(self) -> Controller:
        """A fresh controller as specified (a user's own imported from its module)."""
        return build_controller(self.controller, self.timing)

    def make_observer(self) -> Observer:
        """A fresh observer as specified (a user's own imported from its module)."""
        return build_observer(self.observer, self.timing)

    @property
    def allowed_imports(self) -> frozenset[str]:
        """The modules the user allows this spec's parts to import (docs/trust.md)."""
        return self.controller.allow_import | self.observer.allow_import

    def allowing_import(self, modules: Iterable[str]) -> RunSpec:
        """This spec with ``modules`` allowed to be imported by its parts (a user's own
        controller or observer, by import path; docs/trust.md)."""
        return dataclasses.replace(
            self,
            controller=self.controller.allowing(modules),
            observer=self.observer.allowing(modules),
        )

    def make_robot(self) -> AerialRobot:
        """The robot, rebuilt from its stored URDF and sidecar text."""
        return robot_from_source(self.robot)

    def replace(self, **changes: Any) -> RunSpec:
        """A copy with fields changed (``scenario=...``, ``plant=...``, ...)."""
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        """The spec as a plain document (what :meth:`to_toml` writes)."""
        timing = self.timing
        return {
            "format": SPEC_FORMAT,
            "plant": self.plant,
            "seeds": list(self.seeds),
            "log_every": self.log_every,
            "feedforward": self.feedforward,
            "allocation": self.allocation,
            "fault_detection_delay_s": self.fault_detection_delay_s,
            "timing": {
                "duration_s": timing.duration_s,
                "control_rate_hz": float(self.scenario.control_rate_hz),
                "dt_s": timing.dt_s,
                "n_steps": timing.n_steps,
            },
            "controller": self.controller.as_dict(),
            "observer": self.observer.as_dict(),
            "scenario": scenario_document(self.scenario),
            "robot": self.robot.as_dict(),
        }

    def to_toml(self) -> str:
        """TOML text that :meth:`from_toml` reads back to an equal spec."""
        return tomli_w.dumps(self.as_dict(), multiline_strings=True)

    @classmethod
    def from_dict(
        cls,
        doc: Mapping[str, Any],
        source: str = "<run spec>",
        allow_import: Iterable[str] = (),
    ) -> RunSpec:
        """Inverse of :meth:`as_dict`. Reading imports nothing; a user's part named by
        import path is imported when built, only from a module in ``allow_import``.

        Raises:
            ConfigError: a wrong format, an unknown key, a missing or malformed table, or
                timing that does not match the scenario's (all naming ``source``).
        """
        if not isinstance(doc, Mapping):
            raise ConfigError(f"{source}: a run spec must be a table, not {type(doc).__name__}")
        if doc.get("format") != SPEC_FORMAT:
            raise ConfigError(
                f"{source}: run-spec format {doc.get('format')!r}; this version reads "
                f"{SPEC_FORMAT!r}"
            )
        unknown = [key for key in doc if key not in SPEC_KEYS]
        if unknown:
            raise ConfigError(
                f"{source}: unknown run-spec key {unknown[0]!r}; allowed keys: "
                f"{', '.join(SPEC_KEYS)}"
            )
        for key in ("plant", "seeds", "controller", "observer", "scenario", "robot"):
            if key not in doc:
                raise ConfigError(f"{source}: the run spec lacks {key!r}")
        allowed = allowed_modules(allow_import)
        components = []
        for key in ("controller", "observer"):
            table = doc[key]
            if not (isinstance(table, Mapping) and isinstance(table.get("name"), str)):
                raise ConfigError(f"{source}: [{key}] needs a string 'name'")
            extra = sorted(set(table) - {"name", "options"})
            options = table.get("options", {})
            if extra or not isinstance(options, Mapping):
                raise ConfigError(
                    f"{source}: [{key}] takes a string 'name' and an 'options' table only"
                )
            components.append(ComponentSpec(table["name"], dict(options), allowed))
        if not isinstance(doc["scenario"], Mapping) or not isinstance(doc["robot"], Mapping):
            raise ConfigError(f"{source}: [scenario] and [robot] must be tables")
        scenario = parse_scenario(dict(doc["scenario"]), f"{source} [scenario]")
        try:
            robot = RobotSource.from_dict(dict(doc["robot"]))
        except ConfigError as exc:
            raise ConfigError(f"{source}: {exc}") from None
        spec = cls(
            scenario=scenario,
            plant=doc["plant"],
            controller=components[0],
            observer=components[1],
            robot=robot,
            seeds=tuple(doc["seeds"]) if isinstance(doc["seeds"], list) else doc["seeds"],
            log_every=doc.get("log_every", 1),
            feedforward=doc.get("feedforward", "none"),
            allocation=doc.get("allocation", "pinv"),
            fault_detection_delay_s=doc.get(
                "fault_detection_delay_s", DEFAULT_FAULT_DETECTION_DELAY_S
            ),
        )
        stored = doc.get("timing")
        if isinstance(stored, Mapping):
            timing = spec.timing
            if stored.get("n_steps") != timing.n_steps or stored.get("dt_s") != timing.dt_s:
                raise ConfigError(
                    f"{source}: [timing] (dt_s {stored.get('dt_s')!r}, n_steps "
                    f"{stored.get('n_steps')!r}) disagrees with the scenario's ({timing.dt_s!r}, "
                    f"{timing.n_steps})"
                )
        return spec

    @classmethod
    def from_toml(
        cls, text: str, source: str = "<run spec>", allow_import: Iterable[str] = ()
    ) -> RunSpec:
        """Read a spec written by :meth:`to_toml` (``allow_import``: :meth:`from_dict`)."""
        doc = load_toml(text, source, malformed="malformed run spec TOML")
        return cls.from_dict(doc, source, allow_import)


def run_label(
    controller: str, observer: str, feedforward: str = "none", allocation: str = "pinv"
) -> str:
    """The label of a (controller, observer) pair: ``"nftsmc + fto"``, with ``" + exact
    feed-forward"`` when the run has one and ``" + fault-aware allocation"`` when it does not
    allocate as the paper."""
    label = f"{controller} + {observer}"
    if feedforward != "none":
        label = f"{label} + {feedforward} feed-forward"
    return label if allocation == "pinv" else f"{label} + {allocation} allocation"


class RunKey(NamedTuple):
    """Which run of a study: scenario, controller, observer (``str()``: ``"paper-exp1/nftsmc +
    fto"``, the key format of the studies' JSON)."""

    scenario: str
    controller: str
    observer: str
    feedforward: str = "none"
    allocation: str = "pinv"

    @property
    def label(self) -> str:
        """``"<controller> + <observer>"`` (and the feed-forward and allocation, if not the
        paper's)."""
        return run_label(self.controller, self.observer, self.feedforward, self.allocation)

    def __str__(self) -> str:
        return f"{self.scenario}/{self.label}"


def run_spec(
    scenario: Scenario,
    plant: str = "paper",
    controller: str | Controller = "nftsmc",
    observer: str | Observer = "fto",
    robot: AerialRobot | RobotSource | None = None,
    seeds: Sequence[int] | None = None,
    log_every: int = 1,
    feedforward: str = "none",
    allocation: str = "pinv",
    fault_detection_delay_s: float = DEFAULT_FAULT_DETECTION_DELAY_S,
) -> RunSpec:
    """A validated :class:`RunSpec`.

    Args:
        scenario: the scenario (its seed is the default noise seed).
        plant, controller, observer: names, or built controllers/observers (their options
            are recorded; a user's own by its import path and dataclass fields, see
            :mod:`aero_pin.sim.components`). A controller named on a rotorcraft plant gets
            its default gains sized for the robot (:mod:`aero_pin.control.sizing`; the
            paper's Table 2 on the paper's vehicle; on the ``vehicle`` plant also for its rotor
            lag and sensing delay, :mod:`aero_pin.control.vehicle_model`, and a controller
            given built is checked against that rule); the ``paper`` plant flies the paper's
            vehicle and gains.
        robot: a loaded robot or its record (default: the toolkit's hexarotor).
        seeds: noise seeds, one per batch member (default: the scenario's).
        log_every: keep every n-th sample.
        feedforward: ``none``, ``lumped`` or ``exact``.
        allocation, fault_detection_delay_s: the cascade's allocation and how late its
            ``fault-aware`` form learns the rotors' effectiveness [s] (:class:`RunSpec`).
    """
    if robot is None:
        from aero_pin.robot import load_robot

        robot = load_robot()
    source = robot if isinstance(robot, RobotSource) else RobotSource.of(robot)
    vehicle = VehicleModel.of(scenario) if plant == "vehicle" else None
    if isinstance(controller, str) and plant != "paper":
        loaded = robot if isinstance(robot, AerialRobot) else robot_from_source(robot)
        controller = sized_controller(controller, loaded, vehicle, scenario.timing.dt_s)
    elif vehicle is not None and isinstance(controller, Controller):
        check_vehicle_margin(getattr(controller, "gains", None), vehicle, scenario.timing.dt_s)
    return RunSpec(
        scenario=scenario,
        plant=plant,
        controller=controller_spec(controller, scenario.timing),
        observer=observer_spec(observer, scenario.timing),
        robot=source,
        seeds=(scenario.seed,) if seeds is None else tuple(seeds),
        log_every=log_every,
        feedforward=feedforward,
        allocation=allocation,
        fault_detection_delay_s=fault_detection_delay_s,
    )
