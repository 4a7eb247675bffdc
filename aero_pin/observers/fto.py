"""The paper's finite-time disturbance observer, eqs (13)-(22), corrected (docs/design.md 3.5-3.8).

Per channel, with D* = l1 X2 + F(X2) + gamma (13):

    dX2_hat/dt = -l1 X2_hat + G U                                   (14) auxiliary system
    X_e = X2 - X2_hat,   dX_e/dt = -l1 X_e + D*                       (15)
    dX_e_hat/dt = -l2 X_e_hat + X_e_dot + l2 X_e
                  + l3 sig^(lambda1/lambda2)(X_e_til) + l4 sig^(lambda2/lambda1)(X_e_til)   (16)
    D*_hat = l1 X_e_hat + X_e_dot,   X_e_til = X_e - X_e_hat
    gamma_hat = D*_hat - l1 X2 - F(X2)                                (22), corrected

Corrections (docs/design.md 3.5-3.8): the left side of (16) is d/dt of X_e_hat and the X_e_dot
on its right is the estimate ``z_1`` of Levant's differentiator fed with X_e (item 5, Remark
2); (22) uses the measured X2, not X2_hat (item 6; ``printed_eq22=True`` keeps the printed
form, whose bias is ``l1 (X2 - X2_hat) = l1 X_e`` and grows with the integral of G U);
the finite-time bound (20) is inverted (item 8, :func:`settling_bound_s` against
:func:`printed_eq20_bound_s`).

**The observer reduces to its differentiator** (item 7). The error system (17),
``dX_e_til/dt = -l2 X_e_til - l3 sig^(l1/l2) - l4 sig^(l2/l1)``, holds only if X_e_dot is
exact; the observer starts with X_e_hat = X_e, so X_e_til(0) = 0 and it stays at zero. Then
``gamma_hat = z_1 - l1 X2_hat - F - l1 X_e_til = gamma + (z_1 - dX_e/dt) - l1 X_e_til``:
l2, l3, l4, lambda1 and lambda2 only shape how the differentiator's error leaks into
X_e_til, which enters multiplied by l1 = 0.02. All the accuracy is the differentiator's,
whose order and Lipschitz constant the paper never gives (exposed here as ``order`` and
``lipschitz``; defaults 2 and 50, reasons at
:data:`aero_pin.observers.differentiator.DEFAULT_LIPSCHITZ`). Measured: changing l2, l3,
l4, lambda1, lambda2 by 10x moves gamma_hat by < 1e-6 once started, doubling L by > 1e-4.

What (14) does buy: dX_e/dt = F + gamma + l1 X2_hat has no G U term, so the
differentiator never sees the input's sample-to-sample jumps (the reduced observer's
"direct" form does).

Initialisation (item 7): X2_hat(0) = X2(0), so X_e(0) = X_e_hat(0) = 0, and the
differentiator starts at z_0 = 0, z_1 = F(0) + l1 X2(0) (the exact dX_e/dt for gamma = 0),
so gamma_hat(0) = 0: gravity inside F does not show as a fake 9.8 m/s^2.

Discretisation at the sample time tau: (14) exactly over the zero-order-hold interval
(``X2_hat_k = e^(-l1 tau) X2_hat_{k-1} + (1 - e^(-l1 tau)) / l1 G u_{k-1}``); (16) with the
differentiator's estimate integrated by the trapezoidal rule and the correction terms by
explicit Euler (their Euler chattering floor, about (l3 tau)^(1/(1-lambda1/lambda2)), is
below 1e-7 for the paper's gains).

Odd integers: the paper asks lambda1, lambda2 to be positive odd integers so that
x^(lambda1/lambda2) is real for x < 0. Here sig^p(x) = sign(x) |x|^p is used, which is real
for any p > 0, so any reals with 0 < lambda1 < lambda2 are accepted (no warning).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple

import numpy as np

from aero_pin.exceptions import ConfigError, InvalidGain
from aero_pin.kernels import observers as kernels
from aero_pin.observers.base import CompiledObserver, check_init_inputs
from aero_pin.observers.differentiator import (
    DEFAULT_LIPSCHITZ,
    DEFAULT_ORDER,
    DifferentiatorState,
    LevantDifferentiator,
)

_POW_FLOOR = 1e-150
"""Added to |x| before log in ``x |x|^(p-1)``: keeps the result finite (0 at x = 0) for any
gain below ~1e150, and changes nothing for |x| > 1e-134."""


def _require_gain(name: str, value: object, rule: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InvalidGain(f"FTOGains.{name} = {value!r} is not allowed: {rule}")
    return float(value)


@dataclass(frozen=True)
class FTOGains:
    """Gains of the finite-time observer (paper Section 5.1 defaults).

    Attributes:
        l1: the decay rate of the auxiliary system (14) [1/s], > 0.
        l2: the linear gain of (16) [1/s], > 0.
        l3: the gain of the sig^(lambda1/lambda2) term of (16), > 0.
        l4: the gain of the sig^(lambda2/lambda1) term of (16), > 0.
        lambda1: exponent numerator, 0 < lambda1 < lambda2.
        lambda2: exponent denominator.
    """

    l1: float = 0.02
    l2: float = 5.0
    l3: float = 1.5
    l4: float = 1.0
    lambda1: float = 3.0
    lambda2: float = 5.0

    def __post_init__(self) -> None:
        for name in ("l1", "l2", "l3", "l4"):
            value = _require_gain(name, getattr(self, name), "the paper requires l1..l4 > 0")
            if not value > 0:
                raise InvalidGain(
                    f"FTOGains.{name} = {value!r} is not allowed: the paper requires l1..l4 > 0"
                )
        rule = "the paper requires 0 < lambda1 < lambda2"
        lam1 = _require_gain("lambda1", self.lambda1, rule)
        lam2 = _require_gain("lambda2", self.lambda2, rule)
        if not 0 < lam1 < lam2:
            raise InvalidGain(
                f"FTOGains lambda1 = {lam1!r}, lambda2 = {lam2!r} are not allowed: {rule}"
            )

    @property
    def low_exponent(self) -> float:
        """lambda1 / lambda2, in (0, 1)."""
        return self.lambda1 / self.lambda2

    @property
    def high_exponent(self) -> float:
        """lambda2 / lambda1, > 1."""
        return self.lambda2 / self.lambda1

    @property
    def rho1(self) -> float:
        """rho1 = 2^((lambda1 + lambda2) / (2 lambda2)) l3 (after eq. 19)."""
        return 2.0 ** ((self.lambda1 + self.lambda2) / (2.0 * self.lambda2)) * self.l3

    @property
    def rho2(self) -> float:
        """rho2 = 2^((lambda1 + lambda2) / (2 lambda1)) l4 (after eq. 19)."""
        return 2.0 ** ((self.lambda1 + self.lambda2) / (2.0 * self.lambda1)) * self.l4

    def error_rate(self, x_tilde: np.ndarray) -> np.ndarray:
        """Right side of the error system (17) [1/s] x [X_e]:

        ``-(l2 x + l3 sig^(lambda1/lambda2)(x) + l4 sig^(lambda2/lambda1)(x))``.
        """
        x = np.asarray(x_tilde, dtype=float)
        ax = np.abs(x)
        return -np.sign(x) * (
            self.l2 * ax + self.l3 * ax**self.low_exponent + self.l4 * ax**self.high_exponent
        )


def settling_bound_s(gains: FTOGains) -> float:
    """Corrected finite-time bound T_x of the error system (17) [s] (docs/design.md 3.8).

    Lemma 1 with p = (lambda1 + lambda2) / (2 lambda2), q = (lambda1 + lambda2) / (2 lambda1):
    ``T_x = 2 lambda2 / (rho1 (lambda2 - lambda1)) + 2 lambda1 / (rho2 (lambda2 - lambda1))``.
    It holds for every initial error (the l2 term only speeds convergence up).
    """
    lam1, lam2 = gains.lambda1, gains.lambda2
    return 2.0 * lam2 / (gains.rho1 * (lam2 - lam1)) + 2.0 * lam1 / (gains.rho2 * (lam2 - lam1))


def printed_eq20_bound_s(gains: FTOGains) -> float:
    """The paper's printed eq. (20) [s]: ``(l2 - l1) / (2 rho1 l2) + (l2 - l1) / (2 rho2 l1)``
    with l = lambda; the reciprocal of Lemma 1's factors, so it is far too small."""
    lam1, lam2 = gains.lambda1, gains.lambda2
    return (lam2 - lam1) / (2.0 * gains.rho1 * lam2) + (lam2 - lam1) / (2.0 * gains.rho2 * lam1)


def error_convergence_time_s(gains: FTOGains, x0: float) -> float:
    """Exact time for one channel of (17) to go from ``x0`` to 0 [s].

    ``T(x0) = int_0^|x0| dx / (l2 x + l3 x^(lambda1/lambda2) + l4 x^(lambda2/lambda1))``,
    evaluated by quadrature: on [0, 1] with ``x = w^k``, ``k = 1 / (1 - lambda1/lambda2)``,
    which removes the integrable singularity at 0; above 1 with ``x = e^s``, whose integrand
    decays exponentially.
    """
    from scipy.integrate import quad  # here: it takes ~0.3 s to import, and few runs need it

    x0 = abs(float(x0))
    if x0 == 0.0:
        return 0.0
    a, b = gains.low_exponent, gains.high_exponent

    def rate(x: float) -> float:
        return gains.l2 * x + gains.l3 * x**a + gains.l4 * x**b

    k = 1.0 / (1.0 - a)
    x_split = min(x0, 1.0)
    near, _ = quad(lambda w: k * w ** (k - 1.0) / rate(w**k), 0.0, x_split ** (1.0 / k))
    far = quad(lambda s: math.exp(s) / rate(math.exp(s)), 0.0, math.log(x0))[0] if x0 > 1 else 0.0
    return near + far


class FTOState(NamedTuple):
    """Finite-time observer state at sample k (arrays (N, 6)).

    Attributes:
        x2_hat: auxiliary state X2_hat of (14) [m/s, rad/s].
        xe: X_e = X2 - X2_hat [m/s, rad/s].
        xe_hat: observer state X_e_hat of (16) [m/s, rad/s].
        diff: the differentiator's state on X_e (``diff.z[1]`` estimates dX_e/dt).
    """

    x2_hat: np.ndarray
    xe: np.ndarray
    xe_hat: np.ndarray
    diff: DifferentiatorState


@dataclass(frozen=True)
class FiniteTimeObserver(CompiledObserver):
    """The corrected finite-time observer of eqs (13)-(22) (module docstring).

    Attributes:
        gains: the observer gains (paper defaults).
        order: order of the Levant differentiator on X_e, 1..5.
        lipschitz: its Lipschitz constant L of the (order+1)-th derivative of X_e
            [m/s^(order+2)] (rad on the angle channels).
        printed_eq22: use the printed (22), ``D*_hat - l1 X2_hat - F`` (biased); the
            observer knows F only at the measured state, so F is not re-evaluated at X2_hat.
    """

    gains: FTOGains = field(default_factory=FTOGains)
    order: int = DEFAULT_ORDER
    lipschitz: float = DEFAULT_LIPSCHITZ
    printed_eq22: bool = False
    name = "fto"
    kernel_code = kernels.FTO
    _diff: LevantDifferentiator = field(init=False, repr=False, compare=False)
    _cache: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.gains, FTOGains):
            raise ConfigError(f"FiniteTimeObserver.gains = {self.gains!r} is not an FTOGains")
        if not isinstance(self.printed_eq22, bool):
            raise ConfigError(
                f"FiniteTimeObserver.printed_eq22 = {self.printed_eq22!r} must be True or False"
            )
        object.__setattr__(self, "_diff", LevantDifferentiator(self.order, self.lipschitz))
        object.__setattr__(self, "_cache", {})

    @classmethod
    def from_options(cls, **options: Any) -> FiniteTimeObserver:
        """Build from flat options: the FTOGains fields (l1, ..., lambda2), ``order``,
        ``lipschitz``, ``printed_eq22``, or a whole ``gains`` (an :class:`FTOGains` or its
        fields as a table, as a run spec stores them)."""
        if isinstance(options.get("gains"), Mapping):
            options = dict(options)
            options |= options.pop("gains")
        gain_names = {f.name for f in fields(FTOGains)}
        own = {"gains", "order", "lipschitz", "printed_eq22"}
        unknown = sorted(set(options) - gain_names - own)
        if unknown:
            valid = ", ".join(sorted(gain_names | own))
            raise ConfigError(f"unknown fto option(s) {unknown}; valid options: {valid}")
        gain_values = {k: v for k, v in options.items() if k in gain_names}
        rest = {k: v for k, v in options.items() if k in own}
        if gain_values:
            if "gains" in rest:
                raise ConfigError("give either gains= or individual gains (l1, ...), not both")
            rest["gains"] = FTOGains(**gain_values)
        return cls(**rest)

    @property
    def differentiator(self) -> LevantDifferentiator:
        """The Levant differentiator applied to X_e."""
        return self._diff

    def init_state(self, x2_0: np.ndarray, f_0: np.ndarray, g: np.ndarray) -> FTOState:
        x2_0, f_0, _ = check_init_inputs(x2_0, f_0, g)
        zeros = np.zeros_like(x2_0)
        diff = self._diff.init(zeros, f_0 + self.gains.l1 * x2_0)
        return FTOState(x2_0.copy(), zeros, zeros.copy(), diff)

    def _build_constants(self, dt_s: float) -> np.ndarray:
        gains = self.gains
        own = [
            math.exp(-gains.l1 * dt_s),  # decay of (14) over a period
            -math.expm1(-gains.l1 * dt_s) / gains.l1,  # its input gain [s]
            dt_s / 2.0,
            gains.l1,
            dt_s * gains.l2,
            dt_s * gains.l3,
            dt_s * gains.l4,
            gains.low_exponent - 1.0,
            gains.high_exponent - 1.0,
            _POW_FLOOR,
            float(self.printed_eq22),
        ]
        return np.concatenate([own, self._diff.kernel_constants(dt_s)])

    def pack_state(self, state: FTOState) -> np.ndarray:
        x2_hat = np.asarray(state.x2_hat)
        block = np.empty((x2_hat.shape[0], kernels.FTO_Z_ROW + self.order + 1, x2_hat.shape[1]))
        block[:, 0] = x2_hat
        block[:, 1] = state.xe
        block[:, 2] = state.xe_hat
        block[:, 3] = state.diff.err
        block[:, kernels.FTO_Z_ROW :] = np.moveaxis(state.diff.z, 0, 1)
        return block

    def unpack_state(self, block: np.ndarray) -> FTOState:
        z = np.moveaxis(block[:, kernels.FTO_Z_ROW :], 1, 0)
        diff = DifferentiatorState(z, block[:, 3])
        return FTOState(block[:, 0], block[:, 1], block[:, 2], diff)
