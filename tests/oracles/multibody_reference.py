"""Oracle: the multibody plant's per-stage servo acceleration as it was before the call cut.

Copied from ``aero_pin/plants/multibody.py`` (``MultibodyPlant._stage_accel``, ``_solve_small``,
``_position_point`` and ``_position_point_accel``) before the per-stage Pinocchio calls were
reduced. Per RK stage it makes three calls: one ``pin.aba`` with zero arm torque (a0), one
``pin.computeMinverse(model, data, q)`` (Minv), the arm torque
``tau = Minv_aa^-1 (a_cmd - a0_arm)``, and a second ``pin.aba`` with that torque. The channel
point is one ``pin.centerOfMass`` per state (and one more with the first-stage acceleration).

:class:`ReferenceMultibodyPlant` is the plant with these methods, the "previous
implementation" the new one is checked against; do not optimise this file.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from aero_pin.plants.multibody import MultibodyPlant
from oracles.rotorcraft_period import MultibodyPeriod, contiguous_index


def solve_small(matrix: np.ndarray, rhs: list[float]) -> list[float]:
    """``matrix^-1 rhs`` for the arm's tiny SPD block (closed form up to 2 x 2)."""
    n = len(rhs)
    if n == 1:
        return [rhs[0] / float(matrix[0, 0])]
    if n == 2:
        (m00, m01), (m10, m11) = matrix.tolist()
        r0, r1 = rhs
        det = m00 * m11 - m01 * m10
        return [(m11 * r0 - m01 * r1) / det, (m00 * r1 - m10 * r0) / det]
    return np.linalg.solve(matrix, np.array(rhs)).tolist()


def _servo_indices(plant):
    """The old plant's index helpers, rebuilt from the robot (kept apart from the plant's own
    private attributes so that the oracle survives a change of them)."""
    cache = getattr(plant, "_reference_servo", None)
    if cache is None or cache[0] is not plant.robot:
        robot = plant.robot
        av = contiguous_index(robot.arm_v_idx)
        block = av, av
        if not isinstance(av, slice):
            block = np.ix_(robot.arm_v_idx, robot.arm_v_idx)
        arm_q = [int(i) for i in robot.arm_q_idx]
        arm_v = [int(i) for i in robot.arm_v_idx]
        cache = (robot, av, block, arm_q, arm_v, np.zeros(robot.model.nv))
        plant._reference_servo = cache
    return cache[1:]


def reference_stage_accel(plant, inputs, b: int, j: int, q: np.ndarray, v: np.ndarray):
    """The old ``MultibodyPlant._stage_accel``: ABA, computeMinverse, the solve, ABA again."""
    av, block, arm_q, arm_v, tau = _servo_indices(plant)
    model, data = plant.model, plant.data
    wrench = inputs.wrench[b][j]  # rotor wrench on the base, zero arm torques
    a0 = pin.aba(model, data, q, v, wrench)
    minv = pin.computeMinverse(model, data, q)
    q_list, v_list, a_list = q.tolist(), v.tolist(), a0.tolist()
    kp, kd = plant.kp, plant.kd
    error = [
        ref - kp * q_list[iq] - kd * v_list[iv] - a_list[iv]
        for ref, iq, iv in zip(inputs.servo[j], arm_q, arm_v, strict=True)
    ]
    np.copyto(tau, wrench)
    tau[av] = solve_small(minv[block], error)
    a = pin.aba(model, data, q, v, tau)
    if inputs.extra is not None:
        a[:6] += inputs.extra[b][j]
    return a


class ReferenceMultibodyPlant(MultibodyPeriod, MultibodyPlant):
    """:class:`MultibodyPlant` stepping with the old per-stage acceleration and CoM calls."""

    def _stage_accel(self, inputs, b, j, q, v):
        return reference_stage_accel(self, inputs, b, j, q, v)

    def _position_point(self, state):
        Q, V = state
        model, data = self.model, self._com_data
        pos, vel = np.empty((len(Q), 3)), np.empty((len(Q), 3))
        for b in range(len(Q)):
            pin.centerOfMass(model, data, Q[b], V[b])
            pos[b], vel[b] = data.com[0], data.vcom[0]
        return pos, vel

    def _position_point_accel(self, state, a1):
        # the library's own body, here so that its Pinocchio calls go through this module's
        # ``pin`` (tests/test_multibody_calls.py counts them)
        Q, V = state
        model, data = self.model, self._com_data
        out = np.empty((len(Q), 3))
        for b in range(len(Q)):
            pin.centerOfMass(model, data, Q[b], V[b], a1[b])
            out[b] = data.acom[0]
        return out
