"""Run a :class:`~aero_pin.sim.spec.RunSpec`, or a scenario by names.

``run(spec)`` builds the plant, controller, observer and control law the spec describes,
runs the closed loop for the scenario's duration at its control rate, and returns the
result with the spec inside. ``run_scenario(scenario, plant=..., controller=...,
observer=...)`` is the same from names (or built objects).
"""

from __future__ import annotations

import platform
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from aero_pin import __version__
from aero_pin.control import Controller
from aero_pin.control.allocation import check_allocation
from aero_pin.control.cascade import CascadeLaw
from aero_pin.control.fault_detection import DEFAULT_FAULT_DETECTION_DELAY_S, KnownEffectiveness
from aero_pin.control.feedforward import FeedForward, FeedForwardContext, make_feedforward
from aero_pin.control.law import ChannelLaw, ControlLaw
from aero_pin.control.vehicle_model import VehicleModel
from aero_pin.exceptions import ConfigError
from aero_pin.observers import Observer
from aero_pin.params import NominalVehicle, VehicleParams
from aero_pin.plants import Plant
from aero_pin.plants.factory import make_plant, robot_for_params
from aero_pin.robot.loader import AerialRobot
from aero_pin.robot.source import RobotSource
from aero_pin.scenarios import Scenario
from aero_pin.sim.loop import LoopTiming, check_run_memory, run_closed_loop
from aero_pin.sim.result import SimResult
from aero_pin.sim.spec import RunSpec, run_spec
from aero_pin.timing import Timing


@dataclass(frozen=True)
class Run:
    """What :func:`run` built and got: the parts (for metrics) and the result."""

    result: SimResult
    plant: Plant
    controller: Controller
    observer: object
    spec: RunSpec
    robot: AerialRobot

    @property
    def scenario(self) -> Scenario:
        """The scenario that ran."""
        return self.spec.scenario

    @property
    def thrust_limits_n(self):
        """Per-rotor (min, max) thrust [N] of the robot (infinite for the paper plant)."""
        if self.plant.robot is None:
            return (-np.inf, np.inf)
        return self.robot.thrust_limits_n


def versions() -> dict:
    """Versions of the toolkit and what its numbers depend on."""
    return {
        "aero_pin": __version__,
        "numpy": np.__version__,
        "pinocchio": pin.__version__,
        "python": platform.python_version(),
    }


def make_law(
    plant: Plant,
    controller: Controller,
    timing: Timing,
    feedforward: FeedForward | None = None,
    allocation: str = "pinv",
    fault_detection_delay_s: float = DEFAULT_FAULT_DETECTION_DELAY_S,
) -> ControlLaw:
    """The law that drives ``plant`` at the run's ``timing``: the paper plant takes the six
    virtual inputs directly; a rotorcraft plant needs the cascade (position -> thrust and
    attitude references -> torques -> allocation), built for ``timing``, its allocation
    ``pinv`` (the paper's) or ``fault-aware``, knowing the plant's rotor effectiveness
    ``fault_detection_delay_s`` [s] late (:mod:`aero_pin.control.fault_detection`).

    Raises:
        ConfigError: an unknown allocation, a bad delay, or ``fault-aware`` on the paper
            plant (it has no rotors).
    """
    check_allocation(allocation)
    if plant.robot is None:
        if allocation != "pinv":
            raise ConfigError(
                f"allocation = {allocation!r} needs a plant with rotors; the {plant.name} "
                "plant takes the six virtual inputs"
            )
        return ChannelLaw(controller, feedforward)
    known = None
    if allocation == "fault-aware":
        known = KnownEffectiveness.of(plant, fault_detection_delay_s)
    return CascadeLaw(
        controller,
        plant.robot.allocation,
        plant.robot.thrust_limits_n,
        timing,
        input_gain=plant.nominal.input_gain,
        gravity_m_s2=plant.nominal.gravity_m_s2,
        feedforward=feedforward,
        vehicle=VehicleModel.of(plant),
        known_effectiveness=known,
    )


def feedforward_of(spec: RunSpec, plant: Plant) -> FeedForward:
    """The feed-forward the spec asks for, built for ``plant``."""
    scenario = spec.scenario
    iyy = 1.0 / float(plant.nominal.input_gain[4])
    term = scenario.lumped_arm_term(
        NominalVehicle(1.0 / float(plant.nominal.input_gain[0]), (1.0, iyy, 1.0))
    )
    context = FeedForwardContext(
        robot=plant.robot,
        motion=scenario.arm_motion,
        arm_term=term,
        iyy_kg_m2=iyy,
        timing=spec.timing,
        forces_on_airframe=getattr(plant, "position_point", "airframe CoM") == "airframe CoM",
    )
    return make_feedforward(spec.feedforward, context)


def run(spec: RunSpec, robot: AerialRobot | None = None) -> Run:
    """Simulate ``spec``.

    Args:
        spec: what to run.
        robot: the already loaded robot of ``spec`` (saves rebuilding it from its text);
            it must be the one the spec records.

    Raises:
        ConfigError: ``robot`` is not the spec's robot.
        SimulationDiverged: the run diverged (``.partial`` holds the samples up to then).
    """
    check_run_memory(spec)  # before the plant builds its tables
    if robot is None:
        robot = spec.make_robot()
    elif RobotSource.of(robot).sha256 != spec.robot.sha256:
        raise ConfigError(
            f"robot {robot.name!r} is not the robot of the run spec ({spec.robot.name!r}, "
            f"sha256 {spec.robot.sha256[:12]}...)"
        )
    scenario, seeds = spec.scenario, list(spec.seeds)
    ctrl, obs = spec.make_controller(), spec.make_observer()
    the_plant = make_plant(spec.plant, scenario, seeds, robot=robot)
    law = make_law(
        the_plant, ctrl, spec.timing, feedforward_of(spec, the_plant), spec.allocation,
        spec.fault_detection_delay_s,
    )  # fmt: skip
    x0, v0 = scenario.initial_state(len(seeds))
    metadata = {
        "scenario": scenario.name,
        "plant": spec.plant,
        "controller": ctrl.name,
        "observer": obs.name,
        "label": spec.label,
        "control_law": law.name,
        "robot": robot.name,
        "robot_sha256": spec.robot.sha256,
        "nq": robot.model.nq,
        "seeds": seeds,
        "dt_s": scenario.dt_s,
        "duration_s": scenario.duration_s,
        "log_every": spec.log_every,
        "versions": versions(),
    }
    timing = LoopTiming.of(spec.timing, spec.log_every)
    result = run_closed_loop(
        the_plant, law, obs, x0, v0, scenario.target(len(seeds)), timing, metadata, spec=spec
    )
    return Run(result, the_plant, ctrl, obs, spec, robot)


def run_scenario(
    scenario: Scenario,
    plant: str = "paper",
    controller: str | Controller = "nftsmc",
    observer: str | Observer = "fto",
    seeds: Sequence[int] | None = None,
    log_every: int = 1,
    params: VehicleParams | None = None,
    robot: AerialRobot | None = None,
) -> Run:
    """Simulate ``scenario`` as a batch with one member per seed (default: its own seed).

    ``controller`` and ``observer`` are CLI names or built objects (for gain studies); the
    run spec records their options. ``robot`` is the robot to fly (default: the one
    generated from ``params``, the toolkit's hexarotor by default).

    Raises:
        UnknownNameError: an unknown plant, controller or observer name.
        SimulationDiverged: the run diverged (``.partial`` holds the samples up to then).
    """
    robot = robot or robot_for_params(params)
    spec = run_spec(scenario, plant, controller, observer, robot, seeds, log_every)
    return run(spec, robot)
