"""What each point of a sweep runs: its run specs, built from the base and the point's values.

:func:`build_point` overlays the sweep's base (:class:`~aero_pin.sweep.spec.SweepSpec`) with
its ``[set]`` values and the point's axis values, by dotted name
(:data:`~aero_pin.sweep.spec.NAME_HELP`): the robot (:func:`vehicle_for`, the toolkit's
hexarotor generated for those values: :func:`generated_robot`), the scenario (its document's
values, the ``fault.*`` names as a ``[fault]`` table: :func:`fault_table`, the study's
derived values: :func:`study_adjustments`), the controllers' and observers' options, and the
run's own choices; it returns one run spec per plant and pair (:class:`PointRuns`).
:func:`spec_identity` is what of a run spec a point's key is taken of.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from aero_pin.control.fault_detection import DEFAULT_FAULT_DETECTION_DELAY_S
from aero_pin.control.sizing import sized_controller
from aero_pin.control.vehicle_model import VehicleModel
from aero_pin.exceptions import ConfigError
from aero_pin.params import ArmParams, VehicleParams
from aero_pin.robot.loader import AerialRobot, load_robot_from_text
from aero_pin.robot.source import RobotSource, robot_from_source
from aero_pin.robot.urdf_generator import generate_sidecar, generate_urdf
from aero_pin.scenarios import Scenario, parse_scenario
from aero_pin.scenarios.document import scenario_document
from aero_pin.sim.spec import ComponentSpec, RunSpec, controller_spec, observer_spec
from aero_pin.sweep.spec import (
    FAULT_NAMES,
    Point,
    SweepSpec,
    check_names,
    pair_text,
    parse_pair,
    rotor_list,
)

MASS_DIGITS = 12
"""Arm masses derived from ``robot.arm.mass_fraction`` are rounded to 1e-12 kg (so that the
paper's 0.32 / 4.17 gives the paper's 0.16 + 0.16 kg exactly)."""


def spec_identity(spec: RunSpec) -> dict:
    """A run spec as a plain document whose robot is named by its content hash only (where
    it was loaded from and its mesh folders do not change a number)."""
    doc = spec.as_dict()
    doc["robot"] = {"name": spec.robot.name, "sha256": spec.robot.sha256}
    return doc


def _set_path(doc: Any, path: list[str], value: Any, full: str) -> None:
    """Set ``doc[path...] = value``; integer parts index lists."""
    target = doc
    for i, part in enumerate(path):
        last = i == len(path) - 1
        if isinstance(target, list):
            if not part.isdigit() or int(part) >= len(target):
                raise ConfigError(
                    f"{full}: {part!r} is not an index of a list of {len(target)} entries"
                )
            if last:
                target[int(part)] = value
            else:
                target = target[int(part)]
        elif isinstance(target, dict):
            if last:
                target[part] = value
            else:
                if part not in target:
                    target[part] = {}
                target = target[part]
        else:
            raise ConfigError(f"{full}: {'.'.join(path[:i])} is a value, not a table")


def _plain_value(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple):
        return [_plain_value(v) for v in value]
    return value


def fault_table(values: Mapping[str, Any], where: str, n_rotors: int) -> dict | None:
    """The scenario's ``[fault]`` table for the ``fault.*`` values on a robot with
    ``n_rotors`` rotors (one effectiveness entry per rotor), or None if none is set."""
    given = [n for n in FAULT_NAMES if n in values]
    if not given:
        return None
    missing = [n for n in FAULT_NAMES if n not in values]
    if missing:
        raise ConfigError(f"{where}: {', '.join(given)} needs {', '.join(missing)} as well")
    rotors = rotor_list(values["fault.rotors"], where, n_rotors)
    loss = values["fault.loss_fraction"]
    if isinstance(loss, bool) or not isinstance(loss, int | float) or not 0.0 <= loss <= 1.0:
        raise ConfigError(f"{where}: fault.loss_fraction = {loss!r}: need a number in [0, 1]")
    rho = [1.0 - float(loss) if k + 1 in rotors else 1.0 for k in range(n_rotors)]
    return {
        "reading": "multiplicative",
        "acts_on": "rotors",
        "schedules": [
            {
                "kind": "step",
                "t_step_s": float(values["fault.onset_s"]),
                "rho_after": rho,
                "rho_before": 1.0,
            }
        ],
    }


def vehicle_for(values: Mapping[str, Any], where: str) -> VehicleParams | None:
    """The vehicle the ``robot.*`` values describe, or None if none is set."""
    names = sorted(n for n in values if n.startswith("robot."))
    if not names:
        return None
    vehicle: dict[str, Any] = {}
    arm: dict[str, Any] = {}
    base_arm = ArmParams()
    vehicle_fields = set(VehicleParams.__dataclass_fields__) - {"arm"}
    arm_fields = set(ArmParams.__dataclass_fields__)
    total_mass = None
    for name in names:
        value = _plain_value(values[name])
        rest = name[len("robot.") :]
        if rest.startswith("arm."):
            key = rest[len("arm.") :]
            if key in arm_fields:
                arm[key] = float(value)
            elif key in ("mass_kg", "mass_fraction"):
                total_mass = (key, float(value))
            else:
                raise ConfigError(
                    f"{where}: unknown name {name!r}; robot.arm. takes "
                    f"{', '.join(sorted(arm_fields | {'mass_kg', 'mass_fraction'}))}"
                )
        elif rest in vehicle_fields:
            vehicle[rest] = tuple(value) if isinstance(value, list) else float(value)
        else:
            raise ConfigError(
                f"{where}: unknown name {name!r}; robot. takes {', '.join(sorted(vehicle_fields))}"
                " and robot.arm.<field>"
            )
    try:
        if total_mass is not None:
            if "elbow_mass_kg" in arm or "tip_mass_kg" in arm:
                raise ConfigError(
                    f"{where}: robot.arm.{total_mass[0]} sets both point masses; do not also "
                    "give robot.arm.elbow_mass_kg or robot.arm.tip_mass_kg"
                )
            key, value = total_mass
            airframe = vehicle.get("airframe_mass_kg", VehicleParams().airframe_mass_kg)
            if key == "mass_fraction":
                if not 0.0 < value < 1.0:
                    raise ConfigError(f"{where}: robot.arm.mass_fraction = {value!r}: need (0, 1)")
                value = airframe * value / (1.0 - value)
            share = base_arm.elbow_mass_kg / base_arm.mass_kg
            elbow = round(value * share, MASS_DIGITS)
            arm["elbow_mass_kg"] = elbow
            arm["tip_mass_kg"] = round(value - elbow, MASS_DIGITS)
        return VehicleParams(**vehicle, arm=ArmParams(**{**_arm_dict(base_arm), **arm}))
    except (ConfigError, TypeError) as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _arm_dict(arm: ArmParams) -> dict[str, float]:
    return {name: getattr(arm, name) for name in ArmParams.__dataclass_fields__}


def generated_robot(params: VehicleParams) -> AerialRobot:
    """The toolkit's hexarotor generated for ``params`` (no files: from the generator's text)."""
    return load_robot_from_text(generate_urdf(params), generate_sidecar(params), (), "generated")


@dataclass(frozen=True)
class PointRuns:
    """What one point runs: its run specs (one per plant and pair) and facts of the point.

    Attributes:
        specs: ``{(plant, "controller + observer"): RunSpec}``.
        scenario: the point's scenario.
        robot: the point's robot record.
        is_base: whether the point's robot and arm motion are the base's (for the studies:
            the paper's vehicle and motion when the base is the paper's).
    """

    specs: Mapping[tuple[str, str], RunSpec]
    scenario: Scenario
    robot: RobotSource
    is_base: bool


def build_point(sweep: SweepSpec, point: Point, plants: Sequence[str]) -> PointRuns:
    """The run specs of ``point``: the base overlaid with ``[set]`` and the point's values.

    Raises:
        ConfigError: an unknown name, or a value the scenario, robot or controller refuses.
    """
    where = f"{sweep.source} point {point.index}"
    values = sweep.point_values(point)
    check_names(values, where)
    # robot
    params = vehicle_for(values, where)
    if params is None:
        robot = sweep.robot
    else:
        if sweep.robot.origin != "default":
            raise ConfigError(
                f"{where}: robot.* values generate the toolkit's hexarotor; the base robot is "
                f'{sweep.robot.name!r} ({sweep.robot.origin}): set [base] robot = "default"'
            )
        robot = RobotSource.of(generated_robot(params))
    # scenario
    doc = copy.deepcopy(scenario_document(sweep.scenario))
    for name in sorted(n for n in values if n.startswith("scenario.")):
        _set_path(doc, name.split(".")[1:], _plain_value(values[name]), f"{where}: {name}")
    fault = fault_table(values, where, robot.n_rotors)
    if fault is not None:
        doc["fault"] = fault
    if "seed" in values:
        doc["seed"] = int(values["seed"])
    elif sweep.noise_seeds == "derived":
        doc["seed"] = sweep.derived_seed(point)
    doc = study_adjustments(sweep, doc)
    scenario = parse_scenario(doc, f"{where} [scenario]")
    # controllers, observers, plants
    pairs = (parse_pair(values["pair"], where),) if "pair" in values else sweep.pairs
    if "plant" in values:
        plants = (str(values["plant"]),)
    log_every = int(values.get("log_every", sweep.log_every))
    allocation = values.get("allocation", "pinv")
    delay = values.get("fault_detection_delay_s", DEFAULT_FAULT_DETECTION_DELAY_S)
    specs = {}
    loaded = robot_from_source(robot) if any(p != "paper" for p in plants) else None
    for controller, observer in pairs:
        o_spec = _with_options(observer_spec(observer), values, "observer.options.", where)
        for plant in plants:
            # as run_spec: a named controller on a rotorcraft plant is sized for its robot
            # (loaded is None only when every plant is paper)
            built = (
                controller
                if plant == "paper" or loaded is None
                else sized_controller(
                    controller,
                    loaded,
                    VehicleModel.of(scenario) if plant == "vehicle" else None,
                    scenario.timing.dt_s,
                )
            )
            c_spec = _with_options(controller_spec(built), values, "controller.options.", where)
            spec = RunSpec(
                scenario=scenario,
                plant=plant,
                controller=c_spec,
                observer=o_spec,
                robot=robot,
                seeds=(scenario.seed,),
                log_every=log_every,
                allocation=allocation,
                fault_detection_delay_s=delay,
            )
            spec.make_controller()  # refuses bad gains here, on the client
            spec.make_observer()
            specs[(plant, pair_text((controller, observer)))] = spec
    is_base = robot.sha256 == sweep.robot.sha256 and scenario.arm_motion == (_base_motion(sweep))
    return PointRuns(specs, scenario, robot, is_base)


def _base_motion(sweep: SweepSpec):
    """The arm motion of the base scenario with ``[set]`` applied (no axis)."""
    doc = copy.deepcopy(scenario_document(sweep.scenario))
    for name in sorted(n for n in sweep.fixed if n.startswith("scenario.")):
        _set_path(doc, name.split(".")[1:], _plain_value(sweep.fixed[name]), name)
    doc = study_adjustments(sweep, doc)
    return parse_scenario(doc, f"{sweep.source} [base]").arm_motion


def study_adjustments(sweep: SweepSpec, doc: dict) -> dict:
    """Values a study derives from others: with ``[study] settle_s``, the run lasts until
    ``settle_s`` after the arm motion ends (rounded up to a whole control step)."""
    settle = sweep.study.get("settle_s")
    if settle is not None:
        motion = doc["arm_motion"]
        end = float(motion["start_s"]) + float(motion["duration_s"]) + float(settle)
        rate = float(doc["control_rate_hz"])
        doc["duration_s"] = math.ceil(round(end * rate, 6)) / rate
    return doc


def _with_options(spec: ComponentSpec, values, prefix: str, where: str) -> ComponentSpec:
    names = sorted(n for n in values if n.startswith(prefix))
    if not names:
        return spec
    options = copy.deepcopy(dict(spec.options))
    for name in names:
        path = name[len(prefix) :].split(".")
        _set_path(options, path, _plain_value(values[name]), f"{where}: {name}")
    return ComponentSpec(spec.name, options)
