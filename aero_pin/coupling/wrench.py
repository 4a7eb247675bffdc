"""The arm's own dynamics and the exact wrench it exerts on the airframe (Pinocchio RNEA).

``reaction_wrench`` runs RNEA on the whole free-flyer model. After it, ``data.f[j]`` for an
arm joint j whose parent is the airframe is the wrench the airframe applies to the subtree
of j (gravity included), in joint j's frame. The arm's reaction on the airframe is its
negative, moved to the airframe frame and taken about the airframe's CoM.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from aero_pin.arrays import real_vector, require_unit_quaternion
from aero_pin.robot.loader import AerialRobot, require_robot


@dataclass(frozen=True)
class ArmTerms:
    """Joint-space dynamics of the arm on a fixed, level airframe.

    ``M(q) qdd + C(q, qd) qd + G(q) = tau``.

    Attributes:
        M: inertia matrix (n, n) [kg m^2].
        C: Coriolis matrix (n, n), Christoffel-consistent (M_dot - 2C skew) [kg m^2 / s].
        G: gravity torques (n,) [N m].
    """

    M: np.ndarray
    C: np.ndarray
    G: np.ndarray


def _vector(name: str, value, size: int) -> np.ndarray:
    return real_vector(name, value, size)


def _configuration(robot: AerialRobot, q) -> np.ndarray:
    """A full configuration: nq finite numbers whose base quaternion has unit norm."""
    q = _vector("q", q, robot.model.nq)
    require_unit_quaternion("q[3:7] (the base quaternion x, y, z, w)", q[3:7])
    return q


def arm_terms(robot: AerialRobot, q_arm: np.ndarray, v_arm: np.ndarray) -> ArmTerms:
    """M, C, G of the arm alone with the airframe held fixed and level.

    Args:
        robot: the loaded robot.
        q_arm: arm joint angles (n,) [rad].
        v_arm: arm joint rates (n,) [rad/s].
    """
    require_robot(robot, "arm_terms")
    model = robot.arm_model
    q = _vector("q_arm", q_arm, model.nq)
    v = _vector("v_arm", v_arm, model.nv)
    data = model.createData()
    M = pin.crba(model, data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T
    C = pin.computeCoriolisMatrix(model, data, q, v).copy()
    G = pin.computeGeneralizedGravity(model, data, q).copy()
    return ArmTerms(M=M, C=C, G=G)


def reaction_wrench(
    robot: AerialRobot,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    data: pin.Data | None = None,
) -> np.ndarray:
    """Wrench the arm exerts on the airframe.

    Args:
        robot: the loaded robot.
        q: full configuration (nq,) ``[x y z qx qy qz qw, q_arm]``.
        v: full velocity (nv,) (free-flyer part in the body frame).
        a: full acceleration (nv,) (Pinocchio's spatial acceleration of the free-flyer).
        data: optional reusable ``robot.model.createData()``.

    Returns:
        (6,) ``[fx fy fz tx ty tz]`` in [N] and [N m], in the body frame, about the
        airframe's CoM. Gravity on the arm is included.

    Raises:
        InputTypeError: ``robot`` is not an AerialRobot, or q, v, a are not real numbers.
        DimensionError: q is not (nq,), v or a not (nv,).
        NonFiniteError: NaN or inf in q, v or a.
        QuaternionError: the base quaternion's norm is not 1 within
            ``aero_pin.arrays.QUATERNION_TOLERANCE`` (it is never normalised silently).
    """
    require_robot(robot, "reaction_wrench")
    model = robot.model
    q = _configuration(robot, q)
    v = _vector("v", v, model.nv)
    a = _vector("a", a, model.nv)
    data = data if data is not None else model.createData()
    pin.rnea(model, data, q, v, a)
    on_arm = pin.Force.Zero()
    for j in robot.arm_root_joint_ids:
        on_arm += data.liMi[j].act(data.f[j])
    at_com = pin.SE3(np.eye(3), robot.airframe_com_m).actInv(-on_arm)
    return at_com.vector.copy()


def static_reaction_wrench(robot: AerialRobot, q: np.ndarray, data: pin.Data | None = None):
    """The gravity-only part of ``reaction_wrench``: the arm at rest at ``q`` (6,) [N, N m]."""
    require_robot(robot, "static_reaction_wrench")
    zeros = np.zeros(robot.model.nv)
    return reaction_wrench(robot, q, zeros, zeros, data)
