"""Levant's robust exact differentiator, discretised for a fixed sample time.

Continuous form (Levant 2003, non-recursive), order n, input y(t) with
``|y^(n+1)| <= L``; ``z_i`` estimates ``y^(i)``, ``e = z_0 - y``,
``sig^p(e) = sign(e) |e|^p``:

    dz_i/dt = -k_i L^((i+1)/(n+1)) sig^((n-i)/(n+1))(e) + z_{i+1},   i = 0..n-1
    dz_n/dt = -k_n L sign(e)

The gains ``k_i`` follow from Levant's recursive parameters ``lambda_0..lambda_5 = 1.1, 1.5,
2, 3, 5, 8`` by ``k_0 = lambda_n``, ``k_i = lambda_{n-i} k_{i-1}^((n-i)/(n-i+1))``, which
gives the published non-recursive sets, e.g. n = 2: (2, 2.12, 1.1); n = 3: (3, 4.16, 3.06,
1.1).

Discretisation: the homogeneous discrete differentiator of Livne & Levant (2014, "Proper
discretization of homogeneous differentiators"), sample time tau [s]:

    z_{k+1} = Phi(tau) z_k - tau K(e_k),   Phi_ij = tau^(j-i) / (j-i)!  (j >= i)

i.e. explicit Euler of the correction terms plus the exact Taylor propagation of the chain
of integrators. Chosen over Euler with internal substeps because:

(a) the Taylor map carries a polynomial of degree <= n exactly from sample to sample, so on
    such signals only the homogeneous error map remains; by homogeneity (the error scaled
    by ``L tau^(n+1-i)`` obeys the map for tau = L = 1) it settles to
    ``|z_i - y^(i)| <= mu_i L tau^(n+1-i)``, the continuous differentiator's asymptotic
    accuracy (order 2: mu ~ (3.5, 3.6, 2.1)). The last line's ``sign(e)`` keeps it from
    being exactly zero in floating point: it chatters at that floor.
(b) plain Euler loses this: its z_1 error is O(tau) (about tau |y''| / 2, measured 30x the
    HDD's at 1 kHz for order 2, L = 5), and substeps only divide it by their number,
    multiplying the cost.
(c) one step per sample, no substeps.

The estimate at sample k, ``z_k``, is the one-step prediction made from the samples up to
k - 1; the sample ``y_k`` enters through ``e_k`` at the next step (no algebraic loop, and
the Taylor terms remove the delay for the smooth part of the signal).

Implementation: the compiled kernel
:func:`aero_pin.kernels.observers.differentiator_channel`, elementwise, so a batch of N gives
bit-identical results to N single calls. ``|e|^(1/(n+1))`` is taken as
``exp(log|e| / (n+1))`` and its powers by multiplication.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from aero_pin.exceptions import ConfigError
from aero_pin.kernels import observers as kernels

MAX_ORDER = 5
"""Highest supported order (Levant's published parameter set ends at lambda_5)."""

RECURSIVE_LAMBDAS = (1.1, 1.5, 2.0, 3.0, 5.0, 8.0)
"""Levant's recursive-form parameters lambda_0..lambda_5 (valid for every order n <= 5)."""

DEFAULT_ORDER = 2
"""Default order for the observers. Order 2 is the lowest whose first-derivative estimate
is smooth: its discretisation error on z_1 is ``mu_1 L tau^2`` (mu_1 ~ 3.6), against
``~ 1.1 L tau`` of chattering for order 1 (the super-twisting differentiator). Higher orders
converge more slowly from a jump and amplify noise more."""

DEFAULT_LIPSCHITZ = 50.0
"""Default L for the observers at 1 kHz (the paper gives none, docs/design.md 3.13).

For order 2, L bounds the second derivative of the observed rate (gamma'' plus model
terms). The paper's smooth disturbances have |gamma''| <= 0.2 (0.18 (pi/3)^2 for eq. 40,
0.1 (0.3 pi)^2 for eqs 38-39), so L = 50 leaves a 250x margin for closed-loop content. Their
jumps (fault onsets, the arm term's ends) break any L; the recovery from a unit jump takes
about 3 / sqrt(L) s (0.34 s to within 0.05 at L = 50), while the discretisation floor on
gamma_hat is ``mu_1 L tau^2`` ~ 2e-4 at 1 kHz. Larger L recovers faster (0.23 s at 100)
but passes more noise and raises the floor; L = 500 begins to ring after jumps. With L ~ 2
the recovery takes 1.2-1.7 s, close to the paper's "about 1.3 s": that figure is a
statement about its unstated differentiator gain, not about l2..l4."""

_LOG_FLOOR = 1e-300
"""Added to |e| before the log so that e = 0 gives a finite log. It changes no |e| above
~1e-284 (it is below half an ulp there), and sig^p(0) stays exactly 0 through sign(0)."""


def nonrecursive_gains(order: int) -> np.ndarray:
    """Non-recursive gains k_0..k_n of the order-n differentiator from Levant's lambdas.

    ``k_0 = lambda_n``, ``k_i = lambda_{n-i} k_{i-1}^((n-i)/(n-i+1))``, i = 1..n.
    """
    _check_order(order)
    gains = [RECURSIVE_LAMBDAS[order]]
    for i in range(1, order + 1):
        m = order - i
        gains.append(RECURSIVE_LAMBDAS[m] * gains[-1] ** (m / (m + 1)))
    return np.array(gains)


def _check_order(order: object) -> None:
    if isinstance(order, bool) or not isinstance(order, int | np.integer):
        raise ConfigError(
            f"differentiator order = {order!r} is not allowed: it must be an integer 1..{MAX_ORDER}"
        )
    if not 1 <= order <= MAX_ORDER:
        raise ConfigError(
            f"differentiator order = {order!r} is not allowed: it must be in 1..{MAX_ORDER} "
            f"(Levant's parameters lambda_0..lambda_{MAX_ORDER})"
        )


class DifferentiatorState(NamedTuple):
    """State at sample k.

    Attributes:
        z: estimates ``z_i`` of ``y^(i)(t_k)``, shape ``(n+1,) + y.shape`` ([y] / [s]^i).
        err: ``e_k = z_0(t_k) - y_k``, shape ``y.shape`` ([y]).
    """

    z: np.ndarray
    err: np.ndarray


@dataclass(frozen=True)
class LevantDifferentiator:
    """Robust exact differentiator of order n with Lipschitz constant L, discrete (HDD).

    Attributes:
        order: n, the number of derivatives estimated beyond the signal itself, 1..5.
        lipschitz: L > 0, the bound on ``|y^(n+1)|`` [y] / [s]^(n+1).
    """

    order: int = DEFAULT_ORDER
    lipschitz: float = DEFAULT_LIPSCHITZ
    _gains: np.ndarray = field(init=False, repr=False, compare=False)
    _cache: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _check_order(self.order)
        lip = self.lipschitz
        if (
            isinstance(lip, bool)
            or not isinstance(lip, int | float)
            or not (math.isfinite(lip) and lip > 0)
        ):
            raise ConfigError(
                f"differentiator lipschitz = {lip!r} is not allowed: L must be finite and > 0 "
                "(it bounds |y^(n+1)|)"
            )
        object.__setattr__(self, "order", int(self.order))
        object.__setattr__(self, "lipschitz", float(lip))
        object.__setattr__(self, "_gains", nonrecursive_gains(self.order))
        object.__setattr__(self, "_cache", {})

    @property
    def gains(self) -> np.ndarray:
        """The non-recursive gains k_0..k_n (a copy)."""
        return self._gains.copy()

    def init(self, y0: np.ndarray, dy0: np.ndarray | None = None) -> DifferentiatorState:
        """State at t_0 with ``z_0 = y0``, ``z_1 = dy0`` (default 0) and higher derivatives 0.

        Args:
            y0: first sample, any shape ([y]).
            dy0: a known first derivative at t_0, same shape ([y] / [s]).
        """
        y0 = np.asarray(y0, dtype=float)
        z = np.zeros((self.order + 1,) + y0.shape)
        z[0] = y0
        if dy0 is not None:
            z[1] = dy0
        return DifferentiatorState(z, np.zeros_like(y0))

    def step(self, state: DifferentiatorState, y: np.ndarray, dt_s: float) -> DifferentiatorState:
        """Advance one sample: ``z_k = Phi z_{k-1} - tau K(e_{k-1})``, then ``e_k = z_0 - y_k``.

        Args:
            state: the state at sample k - 1.
            y: the new sample y_k, same shape as the state's signal.
            dt_s: sample time tau = t_k - t_{k-1} [s].

        Returns:
            The state at sample k; ``state.z[i]`` estimates ``y^(i)(t_k)``.
        """
        err = np.array(state.err, dtype=float)
        z = np.array(state.z, dtype=float)
        shape = err.shape
        flat_z = z.reshape(self.order + 1, -1)
        flat_err = err.reshape(-1)
        y = np.broadcast_to(np.asarray(y, dtype=float), shape).reshape(-1)
        kernels.differentiator_batch(self.kernel_constants(dt_s), flat_z, flat_err, y)
        return DifferentiatorState(z, err)

    def kernel_constants(self, dt_s: float) -> np.ndarray:
        """The kernel's constant vector at sample time ``dt_s`` [s] (cached per dt_s).

        Raises:
            ConfigError: ``dt_s`` is not finite and positive.
        """
        consts = self._cache.get(dt_s)
        if consts is None:
            if not (isinstance(dt_s, int | float) and math.isfinite(dt_s) and dt_s > 0):
                raise ConfigError(f"differentiator dt_s = {dt_s!r} is not allowed: it must be > 0")
            consts = kernels.differentiator_constants(
                self.order, self.lipschitz, self._gains, float(dt_s), _LOG_FLOOR
            )
            consts.setflags(write=False)
            self._cache[dt_s] = consts
        return consts
