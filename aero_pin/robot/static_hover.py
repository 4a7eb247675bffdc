"""The static hover of a robot: the level airframe at rest with the arm held at a pose, and
the body wrench the rotors must make to hold it there.

The wrench is ``rnea(q, 0, 0)`` on the free-flyer (gravity alone), its base part moved from
the base-link origin to the airframe CoM: body frame, ``[fx fy fz tx ty tz]`` [N, N m], the
order and point of ``robot.allocation``. With the arm's CoM off the airframe's, it carries the
arm's static moment as well as the weight.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from aero_pin.robot.loader import AerialRobot


def rest_configuration(robot: AerialRobot, q_arm=None) -> np.ndarray:
    """Level airframe at the origin, arm at ``q_arm`` [rad] (default 0, clipped into its
    limits): the configuration q (nq,)."""
    lo = robot.model.lowerPositionLimit[robot.arm_q_idx]
    hi = robot.model.upperPositionLimit[robot.arm_q_idx]
    qa = np.zeros(robot.n_arm) if q_arm is None else np.asarray(q_arm, dtype=float)
    return robot.configuration(q_arm_rad=np.clip(qa, lo, hi))


def hover_wrench(robot: AerialRobot, q_arm=None) -> np.ndarray:
    """(6,) the body wrench about the airframe CoM [N, N m] that holds the robot still at
    hover with the arm at ``q_arm`` [rad] (:func:`rest_configuration`)."""
    model = robot.model
    zero = np.zeros(model.nv)
    hold = pin.rnea(model, model.createData(), rest_configuration(robot, q_arm), zero, zero)[:6]
    return pin.SE3(np.eye(3), robot.airframe_com_m).actInv(pin.Force(hold)).vector.copy()
