"""The arm's reaction wrench on the airframe by one RNEA, for the plants' hot path."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from aero_pin.kernels.rotorcraft import reaction_from_rnea
from aero_pin.robot.loader import BASE_JOINT_ID, AerialRobot


class ArmReaction:
    """The arm's reaction wrench on the airframe, body frame, about the airframe CoM.

    One RNEA on a copy of the model whose airframe is massless: the free-flyer's generalised
    force is then the wrench the airframe applies to the arm (gravity included), and its
    negative is the reaction :func:`aero_pin.coupling.reaction_wrench` defines.
    """

    def __init__(self, robot: AerialRobot) -> None:
        model = pin.Model(robot.model)
        model.inertias[BASE_JOINT_ID] = pin.Inertia.Zero()
        self.model = model
        self.data = model.createData()
        com = np.asarray(robot.airframe_com_m, dtype=float)
        self.has_offset = bool(np.any(com != 0.0))
        """Whether the airframe CoM is off the base-link origin (the wrench is moved)."""
        self.to_com = np.ascontiguousarray(-pin.SE3(np.eye(3), -com).toDualActionMatrix())
        """(6, 6): the free-flyer force -> the reaction about the airframe CoM (sign
        included), used when :attr:`has_offset`."""

    def __call__(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """(6,) ``[fx fy fz tx ty tz]`` [N, N m] at the full-model state (q, v, a)."""
        out = np.empty(6)
        tau = pin.rnea(self.model, self.data, q, v, a)
        reaction_from_rnea(self.to_com, self.has_offset, tau, out)
        return out
