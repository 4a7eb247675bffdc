"""Build a plant by name for a scenario: ``make_plant("multibody", scenario, seeds, params)``.

:data:`PLANTS` holds one constructor per plant a run spec names (the ``--plant`` choices),
:data:`STUDY_PLANTS` those the studies build beside them; both are looked up the one way
(:func:`aero_pin.registry.lookup`).
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from aero_pin.control.sizing import sized_nominal_vehicle
from aero_pin.params import VehicleParams
from aero_pin.plants.base import Plant
from aero_pin.plants.multibody import MultibodyPlant
from aero_pin.plants.paper import PaperPlant
from aero_pin.plants.rigid import RigidExactPlant, RigidLumpedPlant, RigidPitchExactPlant
from aero_pin.plants.vehicle import VehiclePlant
from aero_pin.registry import lookup
from aero_pin.robot import load_robot, write_robot_files
from aero_pin.robot.loader import AerialRobot
from aero_pin.scenarios import Scenario

PlantConstructor = Callable[[Scenario, list[int], VehicleParams, AerialRobot | None], Plant]
"""``(scenario, seeds, params, robot) -> plant``: the signature of every registered plant."""


def robot_for_params(params: VehicleParams | None = None) -> AerialRobot:
    """The generated hexarotor with its arm for ``params`` (default: docs/design.md 2.1)."""
    params = params or VehicleParams()
    if params == VehicleParams():
        return load_robot()
    with tempfile.TemporaryDirectory(prefix="aero_pin_robot_") as folder:
        urdf, _ = write_robot_files(Path(folder), params)
        return load_robot(urdf)


def _timing(scenario: Scenario) -> dict[str, float]:
    return {"dt_s": scenario.dt_s, "duration_s": scenario.duration_s}


def _paper(scenario, seeds, params, robot) -> Plant:
    return PaperPlant(
        params,
        fault=scenario.fault_model(),
        disturbance=scenario.disturbance(seeds, params),
        **_timing(scenario),
    )


def _rotorcraft_options(scenario: Scenario, seeds: list[int]) -> dict:
    """What every rotorcraft plant takes from the scenario."""
    return {
        "fault": scenario.fault_model(),
        "noise": scenario.noise(seeds),
        "arm_motion": scenario.arm_motion,
        **_timing(scenario),
    }


def _rigid_lumped(scenario, seeds, params, robot) -> Plant:
    robot = robot or robot_for_params(params)
    nominal = sized_nominal_vehicle(robot)
    return RigidLumpedPlant(
        robot,
        nominal,
        arm_term=scenario.lumped_arm_term(nominal),
        **_rotorcraft_options(scenario, seeds),
    )


def _rotorcraft_plant(cls, scenario, seeds, params, robot) -> Plant:
    """A rotorcraft plant of class ``cls`` that takes the robot, its nominal model and the
    scenario's common options."""
    robot = robot or robot_for_params(params)
    return cls(robot, sized_nominal_vehicle(robot), **_rotorcraft_options(scenario, seeds))


# Each constructor names its class when called, so a test may put an oracle in its place.
def _rigid_exact(scenario, seeds, params, robot) -> Plant:
    return _rotorcraft_plant(RigidExactPlant, scenario, seeds, params, robot)


def _multibody(scenario, seeds, params, robot) -> Plant:
    return _rotorcraft_plant(MultibodyPlant, scenario, seeds, params, robot)


def _vehicle(scenario, seeds, params, robot) -> Plant:
    robot = robot or robot_for_params(params)
    return VehiclePlant(
        robot,
        sized_nominal_vehicle(robot),
        rotor_dynamics=scenario.rotor_dynamics,
        sensing=scenario.sensing,
        sensor_seeds=seeds,
        wind=scenario.wind,
        aero=scenario.aero,
        arm_servo=scenario.arm_servo,
        **_rotorcraft_options(scenario, seeds),
    )


def _rigid_pitch_exact(scenario, seeds, params, robot) -> Plant:
    return _rotorcraft_plant(RigidPitchExactPlant, scenario, seeds, params, robot)


PLANTS: dict[str, PlantConstructor] = {
    "paper": _paper,
    "rigid-lumped": _rigid_lumped,
    "rigid-exact": _rigid_exact,
    "multibody": _multibody,
    "vehicle": _vehicle,
}
"""The plants a run spec names (``aero-pin simulate --plant``), in rising fidelity."""

PLANT_NAMES = tuple(PLANTS)
"""Plants ``aero-pin simulate --plant`` and a run spec accept."""

STUDY_PLANTS: dict[str, PlantConstructor] = {
    "rigid-pitch-exact": _rigid_pitch_exact,
}
"""Plants the studies build beside :data:`PLANTS` (:func:`make_study_plant`): a run spec does
not name them (``aero_pin.sweep`` hashes them with the run spec they share).
``rigid-pitch-exact`` is the rigid-lumped body with the exact pitch moment of the planned arm
motion as its lumped term (:class:`~aero_pin.plants.rigid.RigidPitchExactPlant`); the
scenario's own arm term is not used."""

STUDY_PLANT_NAMES = tuple(STUDY_PLANTS)
"""The names of :data:`STUDY_PLANTS`."""

RUN_PLANTS: dict[str, PlantConstructor] = {
    name: {**PLANTS, **STUDY_PLANTS}[name]
    for name in (
        "paper",
        "rigid-lumped",
        "rigid-pitch-exact",
        "rigid-exact",
        "multibody",
        "vehicle",
    )
}
"""Every plant a run spec may name, in rising fidelity: :data:`PLANTS` (the fidelity ladder
the command line offers) and the studies' :data:`STUDY_PLANTS`."""


def make_plant(
    name: str,
    scenario: Scenario,
    seeds: Sequence[int],
    params: VehicleParams | None = None,
    robot: AerialRobot | None = None,
) -> Plant:
    """The plant called ``name`` for ``scenario``, one batch member per noise seed.

    Args:
        name: one of :data:`PLANT_NAMES`, or of :data:`STUDY_PLANT_NAMES`.
        scenario: faults, noise, the arm's lumped term and scripted motion, dt, duration.
        seeds: noise seeds, one per batch member.
        params: the paper plant's vehicle (default Table 1), and the vehicle the robot is
            generated from when ``robot`` is None.
        robot: the robot of the rotorcraft plants (default: generated from ``params``).
            Their nominal channel model is the robot's own, its inertia sized for the arm
            (:func:`aero_pin.control.sizing.sized_nominal_vehicle`; Table 1 on the paper's
            vehicle).

    Raises:
        UnknownNameError: ``name`` is not a plant; the message lists the valid ones.
    """
    build = lookup(RUN_PLANTS, name, "plant")
    return build(scenario, [int(s) for s in seeds], params or VehicleParams(), robot)


def make_study_plant(
    name: str,
    scenario: Scenario,
    seeds: Sequence[int],
    robot: AerialRobot,
) -> Plant:
    """A plant of :data:`STUDY_PLANTS` for ``scenario`` flying ``robot``.

    Raises:
        UnknownNameError: ``name`` is not one of :data:`STUDY_PLANT_NAMES` (listed).
    """
    build = lookup(STUDY_PLANTS, name, "study plant")
    return build(scenario, [int(s) for s in seeds], VehicleParams(), robot)
