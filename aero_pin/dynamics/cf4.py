"""A fourth-order commutator-free Lie-group Runge-Kutta step (CF4) on a Pinocchio model."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from aero_pin.kernels import lie_group
from aero_pin.kernels.lie_group import INC, MOVE, V_NEXT, VEL


class CommutatorFreeRK4:
    """Fourth-order commutator-free Lie-group RK (CF4) for ``q_dot = v``, ``v_dot = a(t, q, v)``.

    Celledoni, Marthinsen, Owren (2003), written for Pinocchio's right-trivialised
    ``q (+) dq = integrate(q, dq)`` (the free-flyer's SE(3) exponential of a body twist)::

        Q2 = q (+) h/2 F1            Q3 = q (+) h/2 F2          Q4 = Q2 (+) h (F3 - F1/2)
        q+ = q (+) h (F1/4 + F2/6 + F3/6 - F4/12) (+) h (-F1/12 + F2/6 + F3/6 + F4/4)

    with ``F_i`` the stage velocities (``F1 = v``, ``F_{i+1} = v + c_i h a_i``, classical
    RK4 on v). No exponential Jacobian or linear solve is needed, unlike the local-coordinate
    RK4 of :func:`~aero_pin.dynamics.lie_rk4_step`; both are fourth order (tests measure it).

    Stage accelerations are requested as ``accel(j, q, v)`` with ``j`` the time-table index
    of the stage: 0 (t), 1 (t + h/2, twice), 2 (t + h). The vector combinations between the
    Pinocchio calls are :func:`aero_pin.kernels.lie_group.stage`, on one workspace block
    whose rows the Pinocchio calls read as they are (no copies).
    """

    def __init__(self, model: pin.Model, dt_s: float) -> None:
        self.model = model
        self.dt_s = float(dt_s)
        self._c = lie_group.constants(self.dt_s)
        self._w = np.zeros((lie_group.ROWS, model.nv))
        w = self._w
        self._rows = (w[INC], w[INC + 1], w[INC + 2], w[VEL + 1], w[VEL + 2], w[VEL + 3])
        self._moves = (w[MOVE], w[MOVE + 1])
        self._v_next = w[V_NEXT]

    @property
    def constants(self) -> np.ndarray:
        """The stage combinations' constants at this step (:func:`lie_group.constants`)."""
        return self._c

    def step(self, q: np.ndarray, v: np.ndarray, accel, a1: np.ndarray | None = None):
        """(q, v) one step later; ``a1`` is the first-stage acceleration if already known."""
        model, c, w, stage = self.model, self._c, self._w, lie_group.stage
        to_q2, to_q3, q2_to_q4, vel1, vel2, vel3 = self._rows
        integrate = pin.integrate
        stage(0, c, v, accel(0, q, v) if a1 is None else a1, w)
        q2 = integrate(model, q, to_q2)
        stage(1, c, v, accel(1, q2, vel1), w)
        stage(2, c, v, accel(1, integrate(model, q, to_q3), vel2), w)
        stage(3, c, v, accel(2, integrate(model, q2, q2_to_q4), vel3), w)
        move1, move2 = self._moves
        return integrate(model, integrate(model, q, move1), move2), self._v_next.copy()
