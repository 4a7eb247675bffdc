"""Dryden turbulence of MIL-F-8785C (3.7.2.1, low altitude), as a seeded time series.

Intensities and scale lengths (altitude ``h`` in feet, ``W20`` the wind speed at 20 ft):

    sigma_w = 0.1 W20,   sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4,
    L_w = h,             L_u = L_v = h / (0.177 + 0.000823 h)^1.2   [ft],

valid for 0 < h <= 1000 ft (:data:`MAX_ALTITUDE_M`); the ratios are unitless, so sigma comes
out in the unit of W20 [m/s] and the lengths are converted to metres. A frozen field advected
past the vehicle at the airspeed V gives, with ``T = L / V``, the spectra of the shaping
filters (the spec's transfer functions, driven by unit white noise):

    H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + T_u s),
    H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) T_v s) / (1 + T_v s)^2,
    H_w(s) = sigma_w sqrt(L_w / (pi V)) (1 + sqrt(3) T_w s) / (1 + T_w s)^2,

whose one-sided power spectra ``Phi(omega) = |H(j omega)|^2`` [m^2/s^2 per rad/s] integrate
over ``omega`` in [0, inf) to sigma^2 (:func:`one_sided_psd`).

The filters are realised as ``dx = A x dt + B dW`` with W a unit Wiener process (the spec's
white noise of unit one-sided spectrum is ``sqrt(pi)`` times this), ``y = C x``, and
discretised exactly on a uniform grid of step ``h_s``: ``x_{n+1} = Ad x_n + e_n`` with
``Ad = exp(A h_s)`` and ``e_n ~ N(0, Qd)``, ``Qd = int_0^h exp(A s) B B^T exp(A^T s) ds``, in
closed form (:func:`exact_steps`; the tests check it against Van Loan's matrix exponential).
So the series at the grid times is a sample of the continuous process itself, not of an
approximation. The state starts in its stationary distribution (the Lyapunov covariance,
also in closed form), so the series is stationary from t = 0.

The linear turbulence only (u, v, w); the angular components (p, q, r) are not modelled:
the scale lengths are metres to hundreds of metres, far larger than the vehicle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from aero_pin.kernels.air import filter_series

FT_M = 0.3048
"""One foot [m]."""
MAX_ALTITUDE_M = 1000.0 * FT_M
"""The top of MIL-F-8785C's low-altitude model, 1000 ft [m]."""
TURBULENCE_STREAM = 9_203
"""The random stream of the turbulence (beside a member's seed and ``turbulence_seed``), so it
never repeats the additive noise's or the sensor's numbers."""
STATES = 5
"""Filter states per member: u (1), v (2), w (2)."""


def dryden_intensities(w20_m_s: float, altitude_m: float) -> tuple[np.ndarray, np.ndarray]:
    """``(sigma, length)``: the u, v, w intensities (3,) [m/s] and scale lengths (3,) [m] of
    the low-altitude model (module docstring) at ``altitude_m`` [m] for the wind ``w20_m_s``
    [m/s] at 20 ft."""
    h_ft = altitude_m / FT_M
    ratio = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * w20_m_s
    sigma_uv = sigma_w / ratio**0.4
    length_uv = h_ft / ratio**1.2 * FT_M
    return (
        np.array([sigma_uv, sigma_uv, sigma_w]),
        np.array([length_uv, length_uv, altitude_m]),
    )


def one_sided_psd(
    sigma: float, length_m: float, airspeed_m_s: float, component: int, omega: np.ndarray
) -> np.ndarray:
    """``|H(j omega)|^2``: the spec's one-sided power spectrum of component 0 (u), 1 (v) or 2
    (w) at the angular frequencies ``omega`` [rad/s], [m^2/s^2 per rad/s]."""
    omega = np.asarray(omega, dtype=float)
    tau = length_m / airspeed_m_s
    x = (tau * omega) ** 2
    if component == 0:
        return sigma**2 * 2.0 * tau / math.pi / (1.0 + x)
    return sigma**2 * tau / math.pi * (1.0 + 3.0 * x) / (1.0 + x) ** 2


def shaping_filters(
    sigma: np.ndarray, length_m: np.ndarray, airspeed_m_s: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` (5, 5), (5, 3), (3, 5): the three filters side by side, ``dx = A x dt +
    B dW``, ``y = C x`` [m/s] (module docstring): u first order, v and w in controllable
    form ``x1' = x2``, ``x2' = -a^2 x1 - 2 a x2 + dW``, ``y = sigma T^-1.5 (x1 + sqrt(3) T
    x2)``, ``a = 1/T``."""
    A, B, C = np.zeros((STATES, STATES)), np.zeros((STATES, 3)), np.zeros((3, STATES))
    tau = np.asarray(length_m, dtype=float) / airspeed_m_s
    A[0, 0], B[0, 0], C[0, 0] = -1.0 / tau[0], 1.0, sigma[0] * math.sqrt(2.0 / tau[0])
    for component, first in ((1, 1), (2, 3)):
        t, a = tau[component], 1.0 / tau[component]
        A[first, first + 1] = 1.0
        A[first + 1, first], A[first + 1, first + 1] = -a * a, -2.0 * a
        B[first + 1, component] = 1.0
        gain = sigma[component] * t**-1.5
        C[component, first], C[component, first + 1] = gain, gain * math.sqrt(3.0) * t
    return A, B, C


def _integrals(b: float, h: float) -> tuple[float, float, float]:
    """``I_n = int_0^h s^n exp(-b s) ds`` for n = 0, 1, 2 (a series below ``b h = 1``, where
    the closed forms would cancel)."""
    x = b * h
    if x < 1.0:
        terms = [(-x) ** k / math.factorial(k) for k in range(30)]
        return tuple(  # type: ignore[return-value]
            h ** (n + 1) * sum(t / (n + k + 1) for k, t in enumerate(terms)) for n in range(3)
        )
    e = math.exp(-x)
    return (1.0 - e) / b, (1.0 - e * (1.0 + x)) / b**2, (2.0 - e * (2.0 + 2.0 * x + x * x)) / b**3


def _root2(q00: float, q01: float, q11: float) -> np.ndarray:
    """The lower Cholesky factor of the 2 x 2 covariance ``[[q00, q01], [q01, q11]]``."""
    l00 = math.sqrt(q00)
    l10 = q01 / l00
    return np.array([[l00, 0.0], [l10, math.sqrt(max(q11 - l10 * l10, 0.0))]])


def exact_steps(
    sigma: np.ndarray, length_m: np.ndarray, airspeed_m_s: float, step_s: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(Ad, L_q, L_p, C)``: the filters of :func:`shaping_filters` over one step ``step_s``
    [s] in closed form: the transition ``Ad = exp(A h)`` (5, 5), a factor ``L_q`` of the
    step's noise covariance ``Qd`` (``L_q L_q^T = Qd``), one ``L_p`` of the stationary
    covariance, and the output map C (3, 5) [m/s].

    First order (u, ``a = 1/T``): ``Ad = exp(-a h)``, ``Qd = (1 - exp(-2 a h)) / (2 a)``,
    ``P = 1 / (2 a)``. Second order (v, w): ``exp(A t) = exp(-a t) [[1 + a t, t], [-a^2 t,
    1 - a t]]``, so with ``I_n = int_0^h s^n exp(-2 a s) ds``, ``Qd = [[I2, I1 - a I2],
    [., I0 - 2 a I1 + a^2 I2]]``, and ``P = diag(1 / (4 a^3), 1 / (4 a))``."""
    _, _, C = shaping_filters(sigma, length_m, airspeed_m_s)
    tau = np.asarray(length_m, dtype=float) / airspeed_m_s
    h = step_s
    Ad, L_q, L_p = (
        np.zeros((STATES, STATES)),
        np.zeros((STATES, STATES)),
        np.zeros((STATES, STATES)),
    )
    a = 1.0 / tau[0]
    Ad[0, 0] = math.exp(-a * h)
    L_q[0, 0] = math.sqrt(-math.expm1(-2.0 * a * h) / (2.0 * a))
    L_p[0, 0] = math.sqrt(1.0 / (2.0 * a))
    for component, i in ((1, 1), (2, 3)):
        a = 1.0 / tau[component]
        e = math.exp(-a * h)
        Ad[i : i + 2, i : i + 2] = e * np.array([[1.0 + a * h, h], [-a * a * h, 1.0 - a * h]])
        i0, i1, i2 = _integrals(2.0 * a, h)
        L_q[i : i + 2, i : i + 2] = _root2(i2, i1 - a * i2, i0 - 2.0 * a * i1 + a * a * i2)
        L_p[i, i], L_p[i + 1, i + 1] = math.sqrt(0.25 / a**3), math.sqrt(0.25 / a)
    return Ad, L_q, L_p, C


class DrydenSeries:
    """The turbulence of every member at the nodes ``n h_s`` of a uniform grid, world frame.

    Member m's series is drawn from ``(seeds[m], TURBULENCE_STREAM, seed, block)`` a block of
    ``block_nodes`` grid steps at a time, its filter state carried from block to block (and
    kept at each block's start), so the value at a node is the same however the nodes are
    asked for: one at a time, a chunk at a time, in any grouping.

    Args:
        sigma, length_m: from :func:`dryden_intensities`. airspeed_m_s: V [m/s], > 0.
        axes: the world directions of u, v, w as the columns of (3, 3).
        seeds: one per member. seed: the turbulence's own seed.
        step_s: the grid step h_s [s]. block_nodes: grid steps per block.
    """

    def __init__(
        self,
        sigma: np.ndarray,
        length_m: np.ndarray,
        airspeed_m_s: float,
        axes: np.ndarray,
        seeds: Sequence[int],
        seed: int,
        step_s: float,
        block_nodes: int = 1000,
    ) -> None:
        Ad, root_q, root_p, C = exact_steps(sigma, length_m, airspeed_m_s, step_s)
        self.step_s = step_s
        self.block_nodes = block_nodes
        self._ad, self._root_q = Ad, root_q
        self._c_world = np.asarray(axes, dtype=float) @ C  # (3, 5): state -> world velocity
        self._streams = [(int(s), TURBULENCE_STREAM, int(seed)) for s in seeds]
        start = np.empty((len(self._streams), STATES))
        for m, stream in enumerate(self._streams):
            start[m] = root_p @ np.random.default_rng([*stream, 0]).standard_normal(STATES)
        self._state_at = [start]  # at the start of block 0, 1, ...
        self._blocks: dict[int, np.ndarray] = {}

    def _block(self, j: int) -> np.ndarray:
        """The values at nodes ``j B .. (j + 1) B`` (B + 1, M, 3) [m/s] (two blocks kept)."""
        if j in self._blocks:
            return self._blocks[j]
        for b in range(min(j, len(self._state_at) - 1), j + 1):
            values = np.empty((self.block_nodes + 1, len(self._streams), 3))
            state = self._state_at[b].copy()
            for m, stream in enumerate(self._streams):
                draws = np.random.default_rng([*stream, b + 1]).standard_normal(
                    (self.block_nodes, STATES)
                )
                filter_series(self._ad, self._root_q, self._c_world, state[m], draws, values[:, m])
            if b + 1 == len(self._state_at):
                self._state_at.append(state)
            if b >= j - 1:
                self._blocks[b] = values
        for old in [b for b in self._blocks if b < j - 1]:
            del self._blocks[old]
        return self._blocks[j]

    def at_nodes(self, nodes: np.ndarray) -> np.ndarray:
        """The turbulence at the grid nodes ``nodes`` (T,) (ints >= 0): (T, M, 3) [m/s]."""
        nodes = np.asarray(nodes, dtype=np.int64)
        out = np.empty((nodes.shape[0], len(self._streams), 3))
        if nodes.size == 0:
            return out
        ascending = bool(np.all(nodes[1:] >= nodes[:-1]))  # a stage table's times are
        order = np.arange(nodes.size) if ascending else np.argsort(nodes, kind="stable")
        blocks = nodes[order] // self.block_nodes
        first, last = int(blocks[0]), int(blocks[-1])
        edges = np.searchsorted(blocks, np.arange(first, last + 2))
        for j in range(first, last + 1):
            where = order[edges[j - first] : edges[j - first + 1]]
            if where.size:
                out[where] = self._block(j)[nodes[where] - j * self.block_nodes]
        return out

    def velocity(self, t_s: np.ndarray) -> np.ndarray:
        """The turbulence at times ``t_s`` (T,) [s], each read at its nearest grid node (the
        field is continuous, so the stage table's left limit at ``t_{k+1}`` is the node
        there): (T, M, 3) [m/s]."""
        return self.at_nodes(np.rint(np.asarray(t_s, dtype=float) / self.step_s))
