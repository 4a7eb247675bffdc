"""A fourth-order commutator-free Lie-group Runge-Kutta step (CF4) on a Pinocchio model."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from aero_pin.kernels import lie_group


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
    Pinocchio calls are the kernels of :mod:`aero_pin.kernels.lie_group`.
    """

    def __init__(self, model: pin.Model, dt_s: float) -> None:
        self.model = model
        self.dt_s = float(dt_s)
        h = self.dt_s
        self._final = h * np.array(
            [[0.25, 1.0 / 6, 1.0 / 6, -1.0 / 12], [-1.0 / 12, 1.0 / 6, 1.0 / 6, 0.25]]
        )
        self._weights = h / 6.0 * np.array([1.0, 2.0, 2.0, 1.0])
        self._v = np.empty((4, model.nv))
        self._a = np.empty((4, model.nv))
        self._inc = np.empty((3, model.nv))
        self._moves = np.empty((2, model.nv))

    def step(self, q: np.ndarray, v: np.ndarray, accel, a1: np.ndarray | None = None):
        """(q, v) one step later; ``a1`` is the first-stage acceleration if already known."""
        model, h = self.model, self.dt_s
        vel, acc, inc, moves = self._v, self._a, self._inc, self._moves
        acc[0] = accel(0, q, v) if a1 is None else a1
        lie_group.after_first(h, v, acc, vel, inc)
        q2 = pin.integrate(model, q, inc[0])
        acc[1] = accel(1, q2, vel[1])
        lie_group.after_second(h, v, acc, vel, inc)
        acc[2] = accel(1, pin.integrate(model, q, inc[1]), vel[2])
        lie_group.after_third(h, v, acc, vel)
        acc[3] = accel(2, pin.integrate(model, q2, inc[2]), vel[3])
        v_next = np.empty_like(v)
        lie_group.finish(self._final, self._weights, v, acc, vel, moves, v_next)
        q_next = pin.integrate(model, pin.integrate(model, q, moves[0]), moves[1])
        return q_next, v_next
