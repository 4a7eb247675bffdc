"""Checks a study makes before it computes anything: can it use the given robot?"""

from __future__ import annotations

from aero_pin.exceptions import ConfigError
from aero_pin.robot.loader import CONTROL_ROWS, AerialRobot, control_rank
from aero_pin.scenarios import Scenario


def require_arm_motion_fits(robot: AerialRobot, scenario: Scenario, study: str) -> None:
    """Refuse, before any computation, a robot the scenario's scripted arm cannot drive.

    Raises:
        ConfigError: naming the study, the robot's arm joints and the motion's.
    """
    joints = len(scenario.arm_motion.q0_rad)
    if joints != robot.n_arm:
        raise ConfigError(
            f"{study} cannot use robot {robot.name!r}: scenario {scenario.name!r} scripts "
            f"{joints} arm joints but the robot has {robot.n_arm} "
            f"({', '.join(robot.arm_joint_names) or 'none'}); give the scenario an "
            f"[arm_motion] with {robot.n_arm} angles"
        )


def require_flyable(robot: AerialRobot, study: str) -> None:
    """Refuse a robot the rotorcraft plants cannot fly: any rotor count is flown, but the
    rotors must control thrust, roll, pitch and yaw (allocation rank 4 on those rows; a robot
    loaded without its checks may lack it).

    Raises:
        ConfigError: naming the study, the rotor count and the rank.
    """
    rank = control_rank(robot.allocation)
    if rank < len(CONTROL_ROWS):
        raise ConfigError(
            f"{study} cannot use robot {robot.name!r}: its {robot.n_rotors} rotors' allocation "
            f"has rank {rank} on thrust and the three torques, and the rotorcraft plants need 4"
        )
