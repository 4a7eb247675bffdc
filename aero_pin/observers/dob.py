"""A linear first-order disturbance observer, the comparison observer of the paper's Fig. 2-3.

The paper compares its observer with "the observer described in [35]" without saying what
it is; a standard linear disturbance observer is used here:

    gamma_hat = z + L x2,   dz/dt = -L z - L (f + g u + L x2)

so that ``d gamma_hat/dt = L (gamma - gamma_hat)``: the estimate is the true gamma through
the first-order lag ``L / (s + L)`` (step response ``1 - exp(-L t)``), and it needs no
derivative of the measurement.

Default bandwidth L = 10 rad/s: ten times the paper's disturbance frequencies (0.3 pi and
pi/3 rad/s, eqs 38-40), so a sinusoid loses 0.5 % amplitude and lags 5.4 deg (0.09 s); a
step settles within 2 % in 4 / L = 0.39 s; and L tau = 0.01 at 1 kHz. It is a competent
linear observer, not a strawman; its lag is what the comparison shows.

Discretisation over the sample interval [t_{k-1}, t_k] (tau = t_k - t_{k-1}), exact for a
zero-order-hold input u_{k-1} and for ``w = f + L x2`` linear between its samples:

    z_k = a z_{k-1} - c_u g u_{k-1} - c_prev w_{k-1} - c_now w_k
    a = exp(-L tau), c_u = 1 - a, c_prev = c_u / (L tau) - a, c_now = c_u - c_prev

With constant gamma, f and u over each interval x2 is linear there, so the sampled estimate
equals the continuous lag exactly. Initialisation z_0 = -L x2_0 gives gamma_hat(0) = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from aero_pin.exceptions import InvalidGain
from aero_pin.kernels import observers as kernels
from aero_pin.observers.base import CompiledObserver, check_init_inputs

DEFAULT_BANDWIDTH_RAD_S = 10.0
"""Default DOB bandwidth L [rad/s] (module docstring)."""


class DOBState(NamedTuple):
    """DOB state at sample k (arrays (N, 6)).

    Attributes:
        z: filter state, gamma_hat = z + L x2 [m/s^2, rad/s^2].
        w: f_k + L x2_k, kept for the next interval's first-order hold [m/s^2, rad/s^2].
    """

    z: np.ndarray
    w: np.ndarray


@dataclass(frozen=True)
class LinearDOB(CompiledObserver):
    """First-order linear disturbance observer (module docstring).

    Attributes:
        bandwidth_rad_s: L > 0 [rad/s], the lag's corner frequency.
    """

    bandwidth_rad_s: float = DEFAULT_BANDWIDTH_RAD_S
    name = "dob"
    kernel_code = kernels.DOB
    _cache: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        bw = self.bandwidth_rad_s
        if (
            isinstance(bw, bool)
            or not isinstance(bw, int | float)
            or not (math.isfinite(bw) and bw > 0)
        ):
            raise InvalidGain(
                f"LinearDOB.bandwidth_rad_s = {bw!r} is not allowed: it must be finite and > 0"
            )
        object.__setattr__(self, "bandwidth_rad_s", float(bw))
        object.__setattr__(self, "_cache", {})

    def init_state(self, x2_0: np.ndarray, f_0: np.ndarray, g: np.ndarray) -> DOBState:
        x2_0, f_0, _ = check_init_inputs(x2_0, f_0, g)
        lx2 = self.bandwidth_rad_s * x2_0
        return DOBState(-lx2, f_0 + lx2)

    def _build_constants(self, dt_s: float) -> np.ndarray:
        bw = self.bandwidth_rad_s
        x = bw * dt_s
        decay = math.exp(-x)
        c_u = -math.expm1(-x)
        c_prev = c_u / x - decay
        return np.array([bw, decay, c_u, c_prev, c_u - c_prev])

    def pack_state(self, state: DOBState) -> np.ndarray:
        return np.stack([np.asarray(state.z, dtype=float), state.w], axis=1)

    def unpack_state(self, block: np.ndarray) -> DOBState:
        return DOBState(block[:, 0], block[:, 1])
