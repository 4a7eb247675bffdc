"""Build a plant by name for a scenario: ``make_plant("multibody", scenario, seeds, params)``."""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path

from aero_pin.exceptions import UnknownNameError
from aero_pin.params import VehicleParams
from aero_pin.plants import PLANT_NAMES  # noqa: E402  (one list of names for the package)
from aero_pin.plants.base import Plant
from aero_pin.plants.multibody import MultibodyPlant
from aero_pin.plants.paper import PaperPlant
from aero_pin.plants.rigid import RigidExactPlant, RigidLumpedPlant, RigidPitchExactPlant
from aero_pin.robot import load_robot, write_robot_files
from aero_pin.robot.loader import AerialRobot
from aero_pin.scenarios import Scenario

STUDY_PLANT_NAMES = ("rigid-pitch-exact",)
"""Plants the studies build beside :data:`PLANT_NAMES` (``make_study_plant``): a run spec
does not name them (``aero_pin.sweep`` hashes them with the run spec they share)."""


def robot_for_params(params: VehicleParams | None = None) -> AerialRobot:
    """The generated hexarotor with its arm for ``params`` (default: docs/design.md 2.1)."""
    params = params or VehicleParams()
    if params == VehicleParams():
        return load_robot()
    with tempfile.TemporaryDirectory(prefix="aero_pin_robot_") as folder:
        urdf, _ = write_robot_files(Path(folder), params)
        return load_robot(urdf)


def make_plant(
    name: str,
    scenario: Scenario,
    seeds: Sequence[int],
    params: VehicleParams | None = None,
    robot: AerialRobot | None = None,
) -> Plant:
    """The plant called ``name`` for ``scenario``, one batch member per noise seed.

    Args:
        name: one of :data:`PLANT_NAMES`.
        scenario: faults, noise, the arm's lumped term and scripted motion, dt, duration.
        seeds: noise seeds, one per batch member.
        params: the paper plant's vehicle (default Table 1), and the vehicle the robot is
            generated from when ``robot`` is None.
        robot: the robot of the rotorcraft plants (default: generated from ``params``).
            Their nominal channel model is the robot's own
            (:meth:`~aero_pin.robot.AerialRobot.nominal_vehicle`).

    Raises:
        UnknownNameError: ``name`` is not a plant; the message lists the valid ones.
    """
    if name not in PLANT_NAMES:
        raise UnknownNameError(f"unknown plant {name!r}; valid plants: {', '.join(PLANT_NAMES)}")
    params = params or VehicleParams()
    seeds = [int(s) for s in seeds]
    timing = {"dt_s": scenario.dt_s, "duration_s": scenario.duration_s}
    if name == "paper":
        return PaperPlant(
            params,
            fault=scenario.fault_model(),
            disturbance=scenario.disturbance(seeds, params),
            **timing,
        )
    robot = robot or robot_for_params(params)
    nominal = robot.nominal_vehicle()
    fault, noise = scenario.fault_model(), scenario.noise(seeds)
    if name == "rigid-lumped":
        return RigidLumpedPlant(
            robot,
            nominal,
            arm_term=scenario.lumped_arm_term(nominal),
            arm_motion=scenario.arm_motion,
            fault=fault,
            noise=noise,
            **timing,
        )
    plant = RigidExactPlant if name == "rigid-exact" else MultibodyPlant
    return plant(robot, nominal, fault=fault, noise=noise, arm_motion=scenario.arm_motion, **timing)


def make_study_plant(
    name: str,
    scenario: Scenario,
    seeds: Sequence[int],
    robot: AerialRobot,
) -> Plant:
    """A plant of :data:`STUDY_PLANT_NAMES` for ``scenario`` flying ``robot``.

    ``rigid-pitch-exact``: the rigid-lumped body with the exact pitch moment of the planned
    arm motion as its lumped term (:class:`~aero_pin.plants.rigid.RigidPitchExactPlant`); the
    scenario's own arm term is not used.

    Raises:
        UnknownNameError: ``name`` is not one of :data:`STUDY_PLANT_NAMES`.
    """
    if name not in STUDY_PLANT_NAMES:
        raise UnknownNameError(
            f"unknown study plant {name!r}; valid: {', '.join(STUDY_PLANT_NAMES)}"
        )
    return RigidPitchExactPlant(
        robot,
        robot.nominal_vehicle(),
        fault=scenario.fault_model(),
        noise=scenario.noise([int(s) for s in seeds]),
        arm_motion=scenario.arm_motion,
        dt_s=scenario.dt_s,
        duration_s=scenario.duration_s,
    )
