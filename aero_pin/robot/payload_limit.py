"""The vehicle's physical payload limit: the heaviest point mass at the arm's tip for which a
static hover with full attitude control exists, from the rotor geometry and thrust limits.

At an arm pose ``q`` the level, motionless robot needs the wrench ``w0(q)``
(:func:`aero_pin.robot.static_hover.hover_wrench`); a mass ``m`` at the tip adds
``m w1(q)``, where ``w1`` is the wrench per kilogram at the tip (its weight, and its moment
about the airframe CoM): ``rnea`` is linear in the masses, so ``w1`` is the difference of
the hover wrenches with and without 1 kg at the tip (:func:`aero_pin.robot.payload.
with_tip_payload`). The largest ``m`` with ``A T = w0 + m w1`` for thrusts inside their box is
one linear program in ``(T, m)`` on the closed box (HiGHS), with the rows of
:func:`aero_pin.robot.hover_limit.robot_hover_problem` (``lateral = "zero"``: the lateral force
held at zero). As for the rotor loss (docs/allocation.md), the masses with an interior hover
are an interval whose supremum is the closed LP's optimum when the unloaded robot has an
interior hover, so the answer is exact to HiGHS's tolerance.

This is a static bound: the arm's and the vehicle's accelerations need more thrust still, so
no controller can carry more than it through a motion that passes these poses, and a
controller that carries less stops short of the airframe.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from aero_pin.exceptions import ConfigError
from aero_pin.robot.hover_limit import hover_point, maximise_last, robot_hover_problem
from aero_pin.robot.loader import AerialRobot
from aero_pin.robot.payload import robot_tip_link, with_tip_payload
from aero_pin.robot.static_hover import hover_wrench


@dataclass(frozen=True)
class PayloadLimit:
    """The physical payload limit over a set of arm poses.

    Attributes:
        tip_link: the link the payload hangs from.
        poses_rad: the arm poses (each n_arm angles) [rad].
        per_pose_kg: the largest tip mass with a static hover at each pose [kg] (None: the
            unloaded robot has no interior hover there).
    """

    tip_link: str
    poses_rad: tuple[tuple[float, ...], ...]
    per_pose_kg: tuple[float | None, ...]

    @property
    def worst_index(self) -> int:
        """The pose whose limit is smallest (None counts as below every number)."""
        shown = [-1.0 if m is None else m for m in self.per_pose_kg]
        return int(np.argmin(shown))

    @property
    def worst_kg(self) -> float | None:
        """The smallest limit over the poses [kg]: the heaviest mass held at every pose."""
        return self.per_pose_kg[self.worst_index]

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict: the tip, the worst pose and its limit, and every pose's."""
        return {
            "tip_link": self.tip_link,
            "static_hover_kg": self.worst_kg,
            "worst_pose_rad": list(self.poses_rad[self.worst_index]),
            "first_pose_kg": self.per_pose_kg[0],
            "poses_rad": [list(p) for p in self.poses_rad],
            "per_pose_kg": list(self.per_pose_kg),
        }


def payload_wrenches(
    robot: AerialRobot, q_arm: object, carrying: AerialRobot | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(w0, w1)`` at the arm pose ``q_arm`` [rad]: the unloaded hover wrench and the wrench
    per kilogram at the tip (6,) each [N, N m; N/kg, N m/kg] (module docstring).
    ``carrying``: the robot with 1 kg at its tip, when the caller has it already."""
    loaded = carrying if carrying is not None else with_tip_payload(robot, 1.0)
    w0 = hover_wrench(robot, q_arm)
    return w0, hover_wrench(loaded, q_arm) - w0


def largest_payload(
    robot: AerialRobot, q_arm: object = None, carrying: AerialRobot | None = None
) -> float | None:
    """The largest tip mass [kg] with a static hover at the arm pose ``q_arm`` [rad] (default
    0); None when the unloaded robot has no interior hover there (module docstring).

    Raises:
        RobotModelError: the robot has no arm tip.
    """
    w0, w1 = payload_wrenches(robot, q_arm, carrying)
    problem = robot_hover_problem(robot, wrench=w0)
    if not problem.reachable or not hover_point(problem).full_control:
        return None
    per_kg = robot_hover_problem(robot, wrench=w1)
    if not per_kg.reachable:  # a tip mass asks for a wrench no thrust makes
        return 0.0
    box = list(zip(problem.thrust_min_n, problem.thrust_max_n, strict=True))
    # variables (T, m): maximise m; T in its box; E T - m e1 = e0
    res = maximise_last(problem, None, None, [*box, (0.0, None)], -per_kg.target)
    if res.status != 0:  # cannot happen when the unloaded LP is feasible; stated, not hidden
        raise ConfigError(f"largest_payload: the payload LP failed ({res.message})")
    return float(max(res.x[-1], 0.0))


def payload_limit(robot: AerialRobot, poses_rad: Sequence[object]) -> PayloadLimit:
    """The physical payload limit of ``robot`` at each of the arm poses ``poses_rad`` [rad].

    Raises:
        ConfigError: no poses, or a pose of the wrong length.
        RobotModelError: the robot has no arm tip.
    """
    poses = [tuple(float(x) for x in np.asarray(p, dtype=float).ravel()) for p in poses_rad]
    if not poses:
        raise ConfigError("payload_limit: no arm poses; give one or more")
    for pose in poses:
        if len(pose) != robot.n_arm:
            raise ConfigError(
                f"payload_limit: pose {list(pose)} has {len(pose)} angles; {robot.name} has "
                f"{robot.n_arm} arm joints"
            )
    tip = robot_tip_link(robot)
    carrying = with_tip_payload(robot, 1.0)
    limits = tuple(largest_payload(robot, pose, carrying) for pose in poses)
    return PayloadLimit(tip, tuple(poses), limits)
