"""The rotorcraft cascade in numpy (the per-sample code the compiled kernels replaced)."""

from __future__ import annotations

import copy

import numpy as np

from aero_pin.control.cascade import CascadeLaw, CascadeState
from aero_pin.robot.virtual_input import matvec, virtual_input_from_axis


def thrust_axis(angles: np.ndarray) -> np.ndarray:
    """The body z axis in the world, ``R[:, :, 2]`` (N, 3), from ZYX Euler angles (N, 3)."""
    c, s = np.cos(angles), np.sin(angles)
    cf_ct = c[:, 0] * c[:, 1]
    sp_sf, cp_sf = s[:, 2] * s[:, 0], c[:, 2] * s[:, 0]
    st_cf = s[:, 1] * c[:, 0]
    return np.stack((c[:, 2] * st_cf + sp_sf, s[:, 2] * st_cf - cp_sf, cf_ct), axis=1)


class CascadeLawOracle(CascadeLaw):
    """:class:`CascadeLaw` whose errors, inversion, filter, allocation and virtual inputs are
    numpy, with the controller's ``compute`` called whatever its class."""

    @classmethod
    def of(cls, law: CascadeLaw, controller=None) -> CascadeLawOracle:
        """``law``'s copy as an oracle (same settings and constants), flying ``controller``
        (default: ``law``'s)."""
        oracle = copy.copy(law)
        oracle.__class__ = cls
        if controller is not None:
            oracle.controller = controller
        return oracle

    def _errors(self, state: CascadeState, x1, x2, target):
        e = target - x1
        e[:, 3:5] = state.ref - x1[:, 3:5]
        e_dot = -x2
        e_dot[:, 3:5] = state.ref_rate - x2[:, 3:5]
        xdd_ref = np.zeros_like(x1)
        xdd_ref[:, 3:5] = state.ref_accel
        return e, e_dot, xdd_ref

    def attitude_command(self, u_position: np.ndarray, yaw: np.ndarray):
        u1, u2, u3 = u_position[:, 0], u_position[:, 1], u_position[:, 2]
        thrust = np.sqrt(u1 * u1 + u2 * u2 + u3 * u3)
        s, c = np.sin(yaw), np.cos(yaw)
        tilt = self.settings.max_tilt_rad
        sin_phi = (u1 * s - u2 * c) / np.maximum(thrust, 1e-9)
        phi = np.arcsin(np.minimum(np.maximum(sin_phi, -1.0), 1.0))
        theta = np.arctan2(u1 * c + u2 * s, u3)
        return (
            thrust,
            np.minimum(np.maximum(phi, -tilt), tilt),
            np.minimum(np.maximum(theta, -tilt), tilt),
        )

    def filter_omega(self, ref: np.ndarray, command: np.ndarray) -> np.ndarray:
        omega = np.full_like(ref, self._omega)
        if self._accel_limit is None:
            return omega
        gap = np.maximum(np.abs(command - ref), 1e-300)
        return np.minimum(omega, np.sqrt(self._accel_limit / gap))

    def filter_step(self, ref: np.ndarray, ref_rate: np.ndarray, command: np.ndarray):
        omega, dt = self.filter_omega(ref, command), self._dt
        a = ref - command
        b = ref_rate + omega * a
        decay = np.exp(-omega * dt)
        moved = a + b * dt
        return command + moved * decay, (b - omega * moved) * decay

    def reference_accel(self, ref: np.ndarray, ref_rate: np.ndarray, command: np.ndarray):
        omega = self.filter_omega(ref, command)
        return omega * omega * (command - ref) - 2.0 * omega * ref_rate

    def __call__(self, state: CascadeState, x1, x2, target, f, g, gamma_hat):
        e, e_dot, xdd_ref = self._errors(state, x1, x2, target)
        u, s = self.controller.compute(state.controller, e, e_dot, xdd_ref, f, g, gamma_hat)
        w = self.feedforward(state.k, x1, x2)
        if w is not None:
            u = u - w
        thrust, phi_d, theta_d = self.attitude_command(u[:, :3], x1[:, 5])
        wrench = np.concatenate((thrust[:, None], u[:, 3:6]), axis=1)
        # matvec, not @: BLAS rounds by batch size, and a batch must equal its members
        thrusts = np.minimum(np.maximum(matvec(self._pinv, wrench), self._t_min), self._t_max)
        command = np.stack((phi_d, theta_d), axis=1)
        ref, ref_rate = self.filter_step(state.ref, state.ref_rate, command)
        ref_accel = self.reference_accel(ref, ref_rate, command)
        axis = thrust_axis(x1[:, 3:6])
        u_virtual = virtual_input_from_axis(thrusts, axis, self._input_rows)
        if w is not None:
            u_virtual = u_virtual + w  # the observer sees only what the feed-forward leaves
        next_state = CascadeState(state.controller, ref, ref_rate, ref_accel, state.k + 1)
        return next_state, thrusts, u_virtual, s
