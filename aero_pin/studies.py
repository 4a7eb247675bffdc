"""Checks a study makes before it computes anything: can it use the given robot?"""

from __future__ import annotations

from aero_pin.exceptions import ConfigError
from aero_pin.robot.allocation import CONTROL_ROWS
from aero_pin.robot.loader import AerialRobot
from aero_pin.scenarios import Scenario


def fit_arm_motion(robot: AerialRobot, scenario: Scenario, study: str) -> Scenario:
    """``scenario`` with its arm motion resolved to the robot's arm (``Scenario.for_arm``).

    Refuses, before any computation, a robot the scenario's scripted arm cannot drive: one
    whose joint count differs from a scenario that says ``[arm_motion] fit = "exact"``.

    Raises:
        ConfigError: naming the study, the robot's arm joints and the motion's.
    """
    try:
        return scenario.for_arm(robot.n_arm, f"robot {robot.name!r}")
    except ConfigError as err:
        joints = ", ".join(robot.arm_joint_names) or "none"
        raise ConfigError(f"{study} cannot use robot {robot.name!r} ({joints}): {err}") from None


def require_arm_motion_fits(robot: AerialRobot, scenario: Scenario, study: str) -> None:
    """The check of :func:`fit_arm_motion` alone, for a study that resolves later.

    Raises:
        ConfigError: as :func:`fit_arm_motion`.
    """
    fit_arm_motion(robot, scenario, study)


def require_flyable(robot: AerialRobot, study: str) -> None:
    """Refuse a robot the rotorcraft plants cannot fly: any rotor count is flown, but the
    rotors must control thrust, roll, pitch and yaw (allocation rank 4 on those rows; a robot
    loaded without its checks may lack it).

    Raises:
        ConfigError: naming the study, the rotor count and the rank.
    """
    rank = robot.control_rank()
    if rank < len(CONTROL_ROWS):
        raise ConfigError(
            f"{study} cannot use robot {robot.name!r}: its {robot.n_rotors} rotors' allocation "
            f"has rank {rank} on thrust and the three torques, and the rotorcraft plants need 4"
        )
