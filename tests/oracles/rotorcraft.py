"""The rotorcraft plants' per-period glue as it was in Python scalar arithmetic, before the
compiled kernels (:mod:`aero_pin.kernels.rotorcraft`): the oracle the kernels are checked
against. Mixins override the library plants' methods with the previous code."""

from __future__ import annotations

import numpy as np

from aero_pin.dynamics.attitude import Pose, cross
from aero_pin.exceptions import DimensionError
from aero_pin.plants.multibody import MultibodyPlant
from aero_pin.plants.rigid import TY, RigidExactPlant, RigidLumpedPlant
from aero_pin.plants.rotorcraft import RotorcraftState
from aero_pin.robot.virtual_input import as_thrusts
from oracles.rotorcraft_period import (
    ExactPeriod,
    LumpedPeriod,
    MultibodyPeriod,
    StepInputs,
    _rows,
)

_NO_WRENCH = (0.0,) * 6


class PythonGlue:
    """The previous ``RotorcraftPlant`` glue (poses, channels, inputs, true gamma; the
    library's ``_first_stage`` and ``step`` call these)."""

    def _poses(self, state: RotorcraftState) -> list[Pose]:
        cache = getattr(self, "_poses_cache", None)
        if cache is not None and cache[0] is state:
            return cache[1]
        poses = [Pose(*quat) for quat in state[0][:, 3:7].tolist()]
        self._poses_cache = (state, poses)
        return poses

    def channels(self, state: RotorcraftState) -> tuple[np.ndarray, np.ndarray]:
        """CoM position [m] and ZYX angles [rad]; CoM world velocity [m/s], angle rates [rad/s]."""
        cache = getattr(self, "_channels_cache", None)
        if cache is not None and cache[0] is state:
            return cache[1]
        Q, V = state
        com = self._com
        x1, x2 = [], []
        for pose, q, v in zip(
            self._poses(state), Q[:, :3].tolist(), V[:, :6].tolist(), strict=True
        ):
            omega = v[3:6]
            if self._com_is_origin:
                pos, vel = q, pose.to_world(v[:3])
            else:
                pos = [a + b for a, b in zip(q, pose.to_world(com), strict=True)]
                spin = cross(omega, com)
                vel = pose.to_world([a + b for a, b in zip(v[:3], spin, strict=True)])
            x1.append([*pos, *pose.euler()])
            x2.append([*vel, *pose.euler_rates(*omega)])
        out = (np.array(x1), np.array(x2))
        point = self._position_point(state)
        if point is not None:
            out[0][:, :3], out[1][:, :3] = point
        self._channels_cache = (state, out)
        return out

    def _base_accel(self, pose: Pose, d: list[float]) -> list[float]:
        """Base acceleration (6,) for channel accelerations ``d`` (6,) at ``pose``.

        ``[R^T d_lin + [c]x W d_ang ; W d_ang]``: the airframe CoM (at c in the base frame)
        gets the world acceleration d_lin, the Euler angles d_ang (``a_c = a_o + w_dot x c``
        at the stage's rates).
        """
        alpha = pose.body_rates(*d[3:])
        lin = pose.to_body(d[:3])
        if not self._com_is_origin:
            lin = [x - y for x, y in zip(lin, cross(alpha, self._com), strict=True)]
        return [*lin, *alpha]

    def _fold(self, k: int, wrench, extra: list[list[float]] | None):
        """Hook: fold per-member terms into the base wrench; returns ``(wrench, extra)``.

        ``wrench`` has three stage rows (an array, or a list of one row thrice); ``extra``
        holds the three stages' additive base accelerations (or None).
        """
        return wrench, (None if extra is None else np.array(extra))

    def _prepare(self, state: RotorcraftState, k: int, u: np.ndarray) -> StepInputs:
        thrust_cmd = as_thrusts(u, self.n_rotors)
        n = state[0].shape[0]
        if thrust_cmd.shape[0] != n:
            raise DimensionError(f"u has {thrust_cmd.shape[0]} rows but the state has {n} members")
        rho = self._healthy if self._rho is None else self._rho.stages(k)
        rows = rho.tolist()
        one_stage = rows[0] == rows[1] == rows[2]  # held within the period (step faults)
        if self._rho is None:
            thrust = np.maximum(thrust_cmd, self._thrust_min)[None]
        elif one_stage:
            thrust = np.maximum(rho[0] * thrust_cmd, self._thrust_min)[None]
        else:
            thrust = np.maximum(rho[:, None, :] * thrust_cmd, self._thrust_min)
        np.minimum(thrust, self._thrust_max, out=thrust)
        additive = None
        if self._additive is not None:
            additive = self._additive.stages(k).tolist()  # [stage][member or 0][channel]
            if len(additive[0]) not in (1, n):
                raise DimensionError(
                    f"the additive accelerations have {len(additive[0])} rows but the state "
                    f"has {n} members; give one noise seed per member"
                )
            poses = self._poses(state)
        wrenches, extras = [], []
        for b in range(n):
            # fixed-shape products per member: the same rounding for any batch size
            wrench = thrust[:, b] @ self._allocation_t
            if one_stage:
                wrench = [wrench[0]] * 3
            extra = None
            if additive is not None:
                pose, row = poses[b], b if len(additive[0]) > 1 else 0
                d0, d1, d2 = (stage[row] for stage in additive)
                if d0 == d1 == d2:  # the usual case: held noise, no time-varying fault term
                    extra = [self._base_accel(pose, d0)] * 3
                else:
                    extra = [self._base_accel(pose, d) for d in (d0, d1, d2)]
            wrench, extra = self._fold(k, wrench, extra)
            wrenches.append(wrench)
            extras.append(extra)
        arm = self._arm.stages(k)
        extras = None if extras[0] is None else extras
        return StepInputs(k, thrust, rho, arm, wrenches, extras, self._servo_terms(k))

    def true_gamma(self, state: RotorcraftState, k: int, u: np.ndarray) -> np.ndarray:
        """``xdd - f(x2) - g * u_virtual``, (N, 6).

        ``xdd``: the CoM's world acceleration and the Euler-angle accelerations at the first
        RK stage of the coming period (applied thrust, faults, arm, held additive
        accelerations). ``f``, ``g``: ``self.nominal``. ``u_virtual``: what the commanded
        thrusts ``u`` amount to in the nominal model, as :func:`virtual_input` computes it.
        Scalar arithmetic per member (a test checks it against those functions).
        """
        _, a1 = self._first_stage(state, k, u)
        point_accel = self._position_point_accel(state, a1)
        com, input_allocation = self._com, self._input_allocation
        gain = self.nominal.input_gain.tolist()
        c_phi, c_theta, c_psi = self.nominal.gyro_coeff[3:].tolist()
        g = float(self.nominal.gravity_m_s2)
        rows = []
        u = np.asarray(u, dtype=float)
        for b, (pose, v, a, thrust) in enumerate(
            zip(self._poses(state), state[1][:, :6].tolist(), a1, u, strict=True)
        ):
            a = a[:6].tolist()
            lin, omega, omega_dot = v[:3], v[3:], a[3:]
            # classical CoM acceleration (body): a_lin + w x v_o + w_dot x c + w x (w x c)
            acc = [x + y for x, y in zip(a[:3], cross(omega, lin), strict=True)]
            if not self._com_is_origin:
                whirl = cross(omega, cross(omega, com))
                tangential = cross(omega_dot, com)
                acc = [x + y + z for x, y, z in zip(acc, tangential, whirl, strict=True)]
            rates = pose.euler_rates(*omega)
            dphi, dth, dpsi = rates
            u_z, R = sum((input_allocation[0] * thrust).tolist()), pose.R
            # one fixed-shape product per member: the same rounding for any batch size
            torques = (input_allocation[1:] @ thrust).tolist()
            u_virtual = [u_z * R[2], u_z * R[5], u_z * R[8], *torques]
            drift = (0.0, 0.0, -g, c_phi * dth * dpsi, c_theta * dphi * dpsi, c_psi * dphi * dth)
            linear = pose.to_world(acc) if point_accel is None else point_accel[b].tolist()
            xdd = (*linear, *pose.euler_accelerations(rates, omega_dot))
            rows.append(
                [x - f - gi * ui for x, f, gi, ui in zip(xdd, drift, gain, u_virtual, strict=True)]
            )
        return np.array(rows)

    def log_extra(self, state: RotorcraftState, k: int, u: np.ndarray) -> dict[str, np.ndarray]:
        inputs, a1 = self._first_stage(state, k, u)
        return {
            "base_position_m": self._base_position(state),
            "base_quaternion_xyzw": state[0][:, 3:7],
            "q_arm_rad": self._q_arm(state, inputs),
            "q_arm_ref_rad": _rows(inputs.arm[0, : self.robot.n_arm], state[0].shape[0]),
            "arm_torque_n_m": self._arm_torques(state),
            "rotor_thrust_n": inputs.thrust[0],
            "rotor_thrust_cmd_n": as_thrusts(u, self.n_rotors),
            "rotor_effectiveness": _rows(inputs.effectiveness[0], state[0].shape[0]),
            "arm_wrench_body": self._arm_wrench(state, inputs, a1),
            "measured_channels": np.concatenate(self.channels(state), axis=1),
        }


class PythonRigidFold:
    """The previous rigid-body folding of the additive accelerations into the wrench."""

    def _fold(self, k, wrench, extra):
        """An added base acceleration da is the wrench ``[m da_lin, I da_ang]`` at the CoM."""
        added = self._added_wrench(k, extra)
        if added is None:
            return wrench, None
        held = isinstance(wrench, list)  # one rotor-wrench row for the three stages
        if held and added[0] is added[1] is added[2]:
            return [wrench[0] + added[0]] * 3, None
        return np.add(wrench[0] if held else wrench, added), None

    def _added_wrench(self, k: int, extra: list[list[float]] | None):
        """Per stage, the wrench (6,) of the additive accelerations, or None."""
        if extra is None:
            return None
        if extra[0] is extra[1] is extra[2]:
            return [self._body_wrench(extra[0])] * 3
        return [self._body_wrench(e) for e in extra]

    def _body_wrench(self, accel: list[float]) -> list[float]:
        """``[m a_lin, I a_ang]`` [N, N m]."""
        m, rows = self._mass, self._inertia.tolist()
        lin = [m * accel[0], m * accel[1], m * accel[2]]
        return lin + [r[0] * accel[3] + r[1] * accel[4] + r[2] * accel[5] for r in rows]


class PythonLumpedFold(PythonRigidFold):
    """The previous lumped pitch torque on top of the rigid fold."""

    def _added_wrench(self, k, extra):
        added = super()._added_wrench(k, extra)
        if self._torque_table is None:
            return added
        out = []
        torques = self._torque_table.stages(k).tolist()
        for row, torque in zip(added or [_NO_WRENCH] * 3, torques, strict=True):
            row = list(row)
            row[TY] += torque
            out.append(row)
        return out


class RigidLumpedOracle(PythonLumpedFold, PythonGlue, LumpedPeriod, RigidLumpedPlant):
    """``rigid-lumped`` with the previous glue."""


class RigidExactOracle(PythonRigidFold, PythonGlue, ExactPeriod, RigidExactPlant):
    """``rigid-exact`` with the previous glue."""


class MultibodyOracle(PythonGlue, MultibodyPeriod, MultibodyPlant):
    """``multibody`` with the previous glue (its servo is the library's)."""


def cf4_step_numpy(cf4, q, v, accel, a1=None):
    """The CF4 step as it was in numpy (matrix products for the final combinations)."""
    import pinocchio as pin

    model, h = cf4.model, cf4.dt_s
    half = 0.5 * h
    vel, acc = np.empty((4, model.nv)), np.empty((4, model.nv))
    acc[0] = accel(0, q, v) if a1 is None else a1
    vel[0] = v
    half_v = half * v
    q2 = pin.integrate(model, q, half_v)
    vel[1] = v + half * acc[0]
    acc[1] = accel(1, q2, vel[1])
    q3 = pin.integrate(model, q, half * vel[1])
    vel[2] = v + half * acc[1]
    acc[2] = accel(1, q3, vel[2])
    q4 = pin.integrate(model, q2, h * vel[2] - half_v)
    vel[3] = v + h * acc[2]
    acc[3] = accel(2, q4, vel[3])
    final = h * np.array([[0.25, 1.0 / 6, 1.0 / 6, -1.0 / 12], [-1.0 / 12, 1.0 / 6, 1.0 / 6, 0.25]])
    moves = final @ vel
    q_next = pin.integrate(model, pin.integrate(model, q, moves[0]), moves[1])
    return q_next, v + (h / 6.0 * np.array([1.0, 2.0, 2.0, 1.0])) @ acc
