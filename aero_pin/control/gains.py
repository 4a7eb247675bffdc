"""Validated controller gains: the NFTSMC of eqs (10), (25)-(27) and the conventional SMC baseline.

Every per-channel gain is a read-only float64 array of shape ``(6,)`` in the channel order
``CHANNELS = (x, y, z, phi, theta, psi)``; a scalar given to a constructor is used on every
channel. Units follow the channel: lengths [m] for x, y, z and angles [rad] for phi, theta,
psi (written [m|rad] below).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import ClassVar, Self

import numpy as np

from aero_pin.exceptions import ConfigError, DimensionError, InvalidGain, UnknownNameError
from aero_pin.params import CHANNELS

N_CHANNELS = len(CHANNELS)


def _per_channel(owner: str, name: str, value: object) -> np.ndarray:
    """``value`` (one number or one per channel) as a read-only ``(6,)`` float64 array."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidGain(f"{owner}.{name} = {value!r} is not a number") from None
    if arr.ndim == 0:
        arr = np.full(N_CHANNELS, float(arr))
    if arr.shape != (N_CHANNELS,):
        raise DimensionError(
            f"{owner}.{name} has shape {arr.shape}: give one number or {N_CHANNELS}, "
            f"one per channel ({', '.join(CHANNELS)})"
        )
    arr.setflags(write=False)
    return arr


def _time_scale(owner: str, scale: object) -> np.ndarray:
    """A per-channel time-scale factor (one number or six), each finite and > 0."""
    arr = _per_channel(owner, "time scale", scale)
    _require(owner, "time scale", arr, (arr > 0) & np.isfinite(arr), "time scale > 0")
    return arr


def _require(owner: str, name: str, values: np.ndarray, ok: np.ndarray, constraint: str) -> None:
    """Raise InvalidGain naming the first channel where ``ok`` is False (NaN always fails)."""
    bad = np.flatnonzero(~ok)
    if bad.size:
        i = int(bad[0])
        raise InvalidGain(
            f"{owner}.{name}[{CHANNELS[i]}] = {float(values[i])!r} breaks {constraint}"
        )


def _require_scalar(
    owner: str, name: str, value: float, ok: Callable[[float], bool], rule: str
) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise InvalidGain(f"{owner}.{name} = {value!r} is not a number; need {rule}")
    if not (math.isfinite(value) and ok(float(value))):
        raise InvalidGain(f"{owner}.{name} = {float(value)!r} breaks {rule}")


class _ChannelGains:
    """Shared behaviour of the gain dataclasses: per-channel fields, mappings, equality."""

    PER_CHANNEL: ClassVar[tuple[str, ...]] = ()
    """Names of the per-channel gains, in field order."""

    SCALARS: ClassVar[tuple[str, ...]] = ()
    """Names of the gains shared by all channels."""

    @classmethod
    def default(cls) -> Self:
        """The default gains of this controller."""
        raise NotImplementedError

    def _convert_fields(self) -> None:
        owner = type(self).__name__
        for name in self.PER_CHANNEL:
            object.__setattr__(self, name, _per_channel(owner, name, getattr(self, name)))

    def as_channels(self) -> dict[str, dict[str, float]]:
        """The per-channel gains as ``{channel: {gain: value}}`` (plain floats)."""
        return {
            ch: {name: float(getattr(self, name)[i]) for name in self.PER_CHANNEL}
            for i, ch in enumerate(CHANNELS)
        }

    @classmethod
    def from_channels(
        cls,
        channels: Mapping[str, Mapping[str, float]],
        base: Self | None = None,
        *,
        attitude_follows_theta: bool = True,
        **scalars: float,
    ) -> Self:
        """Gains from ``{channel: {gain: value}}``, starting from ``base``.

        Values not given keep those of ``base`` (``cls.default()`` when None). When the
        mapping sets ``theta`` but neither ``phi`` nor ``psi``, and ``attitude_follows_theta``
        is True, roll and yaw take theta's resulting gains (docs/design.md 1.4: the paper
        controls only x, y, z, theta; roll and yaw reuse the theta gains unless a user gives
        others).
        Shared gains (for NFTSMC ``sigma`` and ``eps``) are passed as keywords.

        Raises:
            UnknownNameError: a channel or gain name is not known (the message lists the
                valid ones).
            ConfigError: a channel's entry is not a mapping.
            InvalidGain: a resulting gain breaks a constraint.
        """
        owner = f"{cls.__name__}.from_channels"
        base = cls.default() if base is None else base
        for ch in channels:
            if ch not in CHANNELS:
                raise UnknownNameError(
                    f"{owner}: unknown channel {ch!r}; valid channels: {', '.join(CHANNELS)}"
                )
        for key in scalars:
            if key not in cls.SCALARS:
                valid = ", ".join(cls.SCALARS) or "(none)"
                raise UnknownNameError(f"{owner}: unknown shared gain {key!r}; valid: {valid}")
        values = {name: np.array(getattr(base, name), dtype=float) for name in cls.PER_CHANNEL}
        for ch, entry in channels.items():
            if not isinstance(entry, Mapping):
                raise ConfigError(
                    f"{owner}: channel {ch!r} must map gain names to numbers, got {entry!r}"
                )
            i = CHANNELS.index(ch)
            for name, value in entry.items():
                if name not in cls.PER_CHANNEL:
                    raise UnknownNameError(
                        f"{owner}: unknown gain {name!r} for channel {ch!r}; valid gains: "
                        f"{', '.join(cls.PER_CHANNEL)}"
                    )
                try:
                    values[name][i] = float(value)
                except (TypeError, ValueError):
                    raise InvalidGain(
                        f"{cls.__name__}.{name}[{ch}] = {value!r} is not a number"
                    ) from None
        if attitude_follows_theta and "theta" in channels:
            i_theta = CHANNELS.index("theta")
            for ch in ("phi", "psi"):
                if ch not in channels:
                    for arr in values.values():
                        arr[CHANNELS.index(ch)] = arr[i_theta]
        shared = {name: getattr(base, name) for name in cls.SCALARS} | scalars
        return cls(**values, **shared)

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, f.name), getattr(other, f.name)) for f in fields(self)
        )

    def __hash__(self) -> int:
        return hash(tuple(np.asarray(getattr(self, f.name)).tobytes() for f in fields(self)))


_TABLE2 = {
    # channel: (a1, a2, k1, k2, alpha, eta, zeta, k), the paper's Table 2.
    "x": (1.42, 1.21, 0.2, 1.0, 0.66, 0.5, 0.3, 3.2),
    "y": (1.45, 1.23, 0.2, 1.0, 0.66, 0.5, 0.3, 3.2),
    "z": (1.52, 1.25, 0.22, 1.0, 0.65, 0.5, 0.3, 3.2),
    "theta": (1.66, 1.35, 0.25, 1.0, 0.65, 0.55, 0.4, 3.25),
}


@dataclass(frozen=True, eq=False)
class NFTSMCGains(_ChannelGains):
    """Gains of the non-singular fast terminal sliding mode controller.

    Surface (25): ``s = e + k1 sig^a1(e) + k2 sig^a2(e_dot)``, ``sig^p(x) = |x|^p sgn(x)``.
    Reaching law (10): ``s_dot = -k |s|^alpha sgn(s) / Phi(s)``,
    ``Phi(s) = eta + zeta / (1 + |s|^(1-alpha) / nu)``, ``nu = sigma |s0|^(1-alpha)``.

    Attributes:
        a1: surface exponent on e, ``1 < a2 < a1 < 2`` [-].
        a2: surface exponent on e_dot, ``1 < a2 < a1 < 2`` [-].
        k1: surface gain on sig^a1(e), > 0 [(m|rad)^(1-a1)].
        k2: surface gain on sig^a2(e_dot), > 0 [(m|rad)^(1-a2) s^a2].
        alpha: reaching-law exponent, ``0 < alpha < 1`` [-].
        eta: Phi's floor as |s| -> inf, > 0 [-].
        zeta: Phi's extra weight near the surface, > 0 [-] (Phi(0) = eta + zeta).
        k: reaching-law coefficient, > 0 [(m|rad)^(1-alpha) / s].
        sigma: nu = sigma |s0|^(1-alpha); the paper does not give it; 1 (docs/design.md 3.9)
            [-].
        eps: floor on |e_dot| in the printed law's two divisions by
            ``k2 a2 |e_dot|^(a2-1)`` [m/s | rad/s]; unused by the standard form.
            Trade-off: that divisor is ``k2 a2 eps^(a2-1)`` while |e_dot| < eps, so a start
            from rest (e_dot = 0) gives a first input of order
            ``k |s0|^alpha / (Phi(s0) k2 a2 eps^(a2-1))``, which grows as eps shrinks (the
            "kick"). A larger eps tames the kick but, while |e_dot| < eps, the law no
            longer cancels the surface dynamics: s_dot = -(|e_dot|/eps)^(a2-1) k |s|^alpha
            sgn(s) / Phi plus a residual ``e_dot (1 + k1 a1 |e|^(a1-1))
            (1 - (|e_dot|/eps)^(a2-1))``, so reaching slows near rest and s is held less
            tightly at 0 as e_dot -> 0 (worse final accuracy). With the default 1e-3 and
            a2 = 1.21 the first input from rest carries 1 / (k2 a2 eps^(a2-1)) = 3.5 times
            the reaching rate k |s0|^alpha / Phi(s0) (15 times at eps = 1e-6), and the
            floor acts only below 1 mm/s (1 mrad/s).

    Raises:
        InvalidGain: a gain breaks its constraint; the message names the field, the
            channel, the value and the constraint.
        DimensionError: a per-channel gain is neither one number nor six.

    Note:
        Lemma 2 also asks eta + zeta < 1. That is a design rule (it keeps Phi < 1, so the
        reaching is faster than the plain |s|^alpha law), not a stability condition: any
        eta, zeta > 0 give finite-time reaching. It is reported by
        :attr:`lemma2_rule_holds`, never refused.
    """

    a1: np.ndarray
    a2: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    alpha: np.ndarray
    eta: np.ndarray
    zeta: np.ndarray
    k: np.ndarray
    sigma: float = 1.0
    eps: float = 1e-3

    PER_CHANNEL: ClassVar[tuple[str, ...]] = ("a1", "a2", "k1", "k2", "alpha", "eta", "zeta", "k")
    SCALARS: ClassVar[tuple[str, ...]] = ("sigma", "eps")

    def __post_init__(self) -> None:
        self._convert_fields()
        own = "NFTSMCGains"
        a1, a2 = self.a1, self.a2
        _require(own, "alpha", self.alpha, (self.alpha > 0) & (self.alpha < 1), "0 < alpha < 1")
        _require(own, "a2", a2, a2 > 1, "1 < a2 < a1 < 2")
        _require(own, "a1", a1, a1 < 2, "1 < a2 < a1 < 2")
        bad = np.flatnonzero(~(a2 < a1))
        if bad.size:
            i, ch = int(bad[0]), CHANNELS[int(bad[0])]
            raise InvalidGain(
                f"{own}.a2[{ch}] = {float(a2[i])!r} with a1[{ch}] = {float(a1[i])!r} "
                "breaks 1 < a2 < a1 < 2"
            )
        for name in ("k1", "k2", "eta", "zeta", "k"):
            values = getattr(self, name)
            _require(own, name, values, (values > 0) & np.isfinite(values), f"{name} > 0")
        _require_scalar(own, "sigma", self.sigma, lambda v: v > 0, "sigma > 0")
        _require_scalar(own, "eps", self.eps, lambda v: v > 0, "eps > 0")
        object.__setattr__(self, "sigma", float(self.sigma))
        object.__setattr__(self, "eps", float(self.eps))

    @classmethod
    def paper_table2(cls, *, sigma: float = 1.0, eps: float = 1e-3) -> NFTSMCGains:
        """The paper's Table 2; roll and yaw reuse theta's gains (docs/design.md 1.4)."""
        rows = [_TABLE2["theta" if ch in ("phi", "psi") else ch] for ch in CHANNELS]
        columns = np.array(rows).T
        return cls(*columns, sigma=sigma, eps=eps)

    @classmethod
    def default(cls) -> NFTSMCGains:
        """Table 2 (see :meth:`paper_table2`)."""
        return cls.paper_table2()

    def time_scaled(self, scale: object) -> NFTSMCGains:
        """The gains of a standard-form loop ``scale`` times faster on each channel (one
        number or six): ``k2 -> k2 / scale^a2`` and ``k -> scale^2 k``.

        With ``e(t) = e~(scale t)`` the surface (25) keeps its value (``e_dot`` grows by
        ``scale``, ``k2 sig^a2(e_dot)`` does not) and the standard law commands ``scale^2``
        times the acceleration: its equivalent term ``sig^(2-a2)(e_dot) / (k2 a2)`` grows by
        ``scale^(2-a2) scale^a2`` and its reaching term ``k |s|^alpha / Phi`` by the factor
        on k. So the closed loop is the same in the faster time, and the disturbance it holds
        at the same errors grows by ``scale^2``. (The printed form divides its reaching term
        by ``k2 a2 |e_dot|^(a2-1)``, which shrinks by ``scale``; it would need ``k -> scale
        k`` and a scaled eps, and is not what this gives.) a1, a2, k1, alpha, eta, zeta,
        sigma, eps are unchanged; a channel with ``scale == 1`` keeps its gains exactly.

        Raises:
            InvalidGain: a scale is not finite and > 0.
        """
        lam = _time_scale("NFTSMCGains.time_scaled", scale)
        faster = lam != 1.0
        k2 = np.where(faster, self.k2 / lam**self.a2, self.k2)
        k = np.where(faster, self.k * lam**2, self.k)
        rest = {name: getattr(self, name) for name in ("a1", "a2", "k1", "alpha", "eta", "zeta")}
        return NFTSMCGains(**rest, k2=k2, k=k, sigma=self.sigma, eps=self.eps)

    @property
    def lemma2_rule_holds(self) -> np.ndarray:
        """Per channel, whether Lemma 2's design rule eta + zeta < 1 holds, shape ``(6,)``."""
        return self.eta + self.zeta < 1


# SMC baseline defaults, chosen so that the baseline converges as fast as the NFTSMC with
# Table 2 gains (see SMCGains). Per channel x, y, z, phi, theta, psi.
_SMC_C = (1.85, 2.2, 2.3, 3.35, 3.35, 3.35)
_SMC_EPS_SW = (0.1,) * N_CHANNELS
_SMC_K_P = (3.2, 3.2, 3.2, 3.25, 3.25, 3.25)


@dataclass(frozen=True, eq=False)
class SMCGains(_ChannelGains):
    """Gains of the conventional sliding mode baseline.

    Surface ``s = c e + e_dot``; reaching law ``s_dot = -eps_sw sign(s) - k_p s``. On the
    surface the error decays as ``exp(-c t)``; the reaching time from s0 is
    ``ln(1 + k_p |s0| / eps_sw) / k_p``.

    Attributes:
        c: surface slope, > 0 [1/s].
        eps_sw: switching gain, > 0 [m/s^2 | rad/s^2]. It must exceed what the observer
            leaves uncompensated for the baseline to be robust, and it sets the chattering.
        k_p: proportional reaching gain, > 0 [1/s].

    Defaults (the paper gives none; docs/design.md 3.13), chosen for a fair comparison:

    - ``k_p`` = Table 2's reaching coefficient k of the same channel (3.2, or 3.25 for the
      attitude channels), so both laws pull towards the surface with the same coefficient.
    - ``eps_sw`` = 0.1 on every channel: about 5x the paper's noise bound D = 0.018 and just
      above the 0.08 observation error the paper reports after an abrupt fault, i.e. the
      smallest switching gain that still covers the residual uncertainty. A larger one
      would only add chattering.
    - ``c`` = 1.85, 2.2, 2.3 [1/s] for x, y, z and 3.35 [1/s] for phi, theta, psi: with
      these, from rest at the errors of the paper's first experiment (0.4 m, 0.2 m, 0.2 m,
      0.1 rad) and with perfect compensation, the baseline's 2 % settling time matches the
      NFTSMC's with Table 2 gains (2.42, 2.10, 2.02, 1.48 s; closed loop at 1 kHz). A
      linear surface converges exponentially and the terminal one in finite time, so the
      match holds at that amplitude and drifts away from it (tests/test_control.py checks
      it at the reference amplitudes).

    Raises:
        InvalidGain: a gain is not > 0 (the message names field, channel, value).
        DimensionError: a gain is neither one number nor six.
    """

    c: np.ndarray = field(default_factory=lambda: np.array(_SMC_C))
    eps_sw: np.ndarray = field(default_factory=lambda: np.array(_SMC_EPS_SW))
    k_p: np.ndarray = field(default_factory=lambda: np.array(_SMC_K_P))

    PER_CHANNEL: ClassVar[tuple[str, ...]] = ("c", "eps_sw", "k_p")

    def __post_init__(self) -> None:
        self._convert_fields()
        for name in self.PER_CHANNEL:
            values = getattr(self, name)
            _require("SMCGains", name, values, (values > 0) & np.isfinite(values), f"{name} > 0")

    @classmethod
    def default(cls) -> SMCGains:
        """The documented defaults (see the class docstring)."""
        return cls()

    def time_scaled(self, scale: object) -> SMCGains:
        """The gains of a loop ``scale`` times faster on each channel (one number or six).

        With ``e(t) = e~(scale t)``: ``s = c e + e_dot`` grows by ``scale`` if ``c -> scale
        c``, and ``s_dot = -eps_sw sign(s) - k_p s`` (which grows by ``scale^2``) holds with
        ``k_p -> scale k_p`` and ``eps_sw -> scale^2 eps_sw``. A channel with ``scale == 1``
        keeps its gains exactly.

        Raises:
            InvalidGain: a scale is not finite and > 0.
        """
        lam = _time_scale("SMCGains.time_scaled", scale)
        faster = lam != 1.0
        return SMCGains(
            c=np.where(faster, self.c * lam, self.c),
            eps_sw=np.where(faster, self.eps_sw * lam**2, self.eps_sw),
            k_p=np.where(faster, self.k_p * lam, self.k_p),
        )
