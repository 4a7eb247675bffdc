"""Non-singular fast terminal sliding mode control: surface (25), law (27), reaching law (10).

Per channel, with ``sig^p(x) = |x|^p sgn(x) = |x|^(p-1) x`` and ``D = k2 a2 |e_dot|^(a2-1)``:

- surface (25): ``s = e + k1 sig^a1(e) + k2 sig^a2(e_dot)``
- its rate (26), gamma's sign corrected (docs/design.md 3.10):
  ``s_dot = e_dot (1 + k1 a1 |e|^(a1-1)) + D (xdd_ref - f - g u - gamma)``
- reaching term ``r = k |s|^alpha sgn(s) / Phi(s)`` of law (10), see :mod:`.reaching_law`.

Two forms (docs/design.md 3.11):

``printed``, eq. (27) with ``D_eps = k2 a2 max(|e_dot|, eps)^(a2-1)``::

    u = (1/g) [xdd_ref - f - gamma_hat + (r + e_dot (1 + k1 a1 |e|^(a1-1))) / D_eps]

  so that, while |e_dot| >= eps, ``s_dot = -r + D (gamma_hat - gamma)``: s obeys (10)
  exactly under perfect compensation. At e_dot = 0 (a start from rest) eq. (27) divides by 0;
  the floor eps trades that kick against accuracy (see :class:`NFTSMCGains`).

``standard`` (default), the usual non-singular TSM form::

    u = (1/g) [xdd_ref - f - gamma_hat + sig^(2-a2)(e_dot) (1 + k1 a1 |e|^(a1-1)) / (k2 a2) + r]

  Only the equivalent-control term is divided by D, and ``e_dot / D = sig^(2-a2)(e_dot) /
  (k2 a2)`` is finite because 2 - a2 > 0. Substituting: ``s_dot = e_dot (1 + k1 a1
  |e|^(a1-1)) - D sig^(2-a2)(e_dot) (1 + k1 a1 |e|^(a1-1)) / (k2 a2) + D (gamma_hat - gamma
  - r)``, and ``D sig^(2-a2)(e_dot) / (k2 a2) = e_dot``, so

      s_dot = k2 a2 |e_dot|^(a2-1) (-r + gamma_hat - gamma).

  V = s^2 / 2 then has ``V_dot = -D s r <= 0`` under perfect compensation: the reaching rate
  is law (10) scaled by D >= 0, which vanishes only where e_dot = 0, a set the trajectory
  leaves at once because e_ddot = -r there. The closed form of (10) is therefore the printed
  form's reaching time, not the standard form's.

The law itself is the compiled kernel :func:`aero_pin.kernels.channel_laws.nftsmc_row`;
this class holds the gains and builds the per-member parameter block it reads.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from aero_pin.compiled_form import overrides
from aero_pin.control.base import (
    ControllerState,
    SlidingModeController,
    as_batch,
    compiled_law,
    tile,
)
from aero_pin.control.gains import NFTSMCGains
from aero_pin.control.reaching_law import nu_from_s0, reaching_time
from aero_pin.exceptions import UnknownNameError
from aero_pin.kernels import channel_laws

FORMS = ("standard", "printed")
"""Valid ``form`` names of :class:`NFTSMC`."""

_TINY = np.finfo(float).tiny
"""Floor on |e_dot| and |s| before a power, so that the divisions by |e_dot|^(a2-1) and
|s|^alpha stay finite; it changes nothing above 2.2e-308."""


@dataclass(frozen=True)
class NFTSMCState(ControllerState):
    """Run state of :class:`NFTSMC`: nu from s0, and the gains tiled to ``(N, 6)``.

    Attributes:
        s0: initial sliding variable [m|rad], ``(N, 6)``.
        nu: Phi's scale ``max(sigma |s0|^(1-alpha), NU_FLOOR)`` [(m|rad)^(1-alpha)].
        k1, k2, a1m1, a2m1, alpha: k1, k2, a1 - 1, a2 - 1, alpha, tiled.
        eta_over_k, zeta_nu_over_k: ``eta / k`` and ``zeta nu / k``, so that
            ``Phi / k = eta/k + (zeta nu / k) / (nu + |s|^(1-alpha))``.
        c_eq0, c_eq1: ``1 / (k2 a2)`` and ``k1 a1 / (k2 a2)``.
        floor: ``tiny`` (2.2e-308) on |e_dot| and |s| before the powers.
        d_floor: floor on |e_dot|^(a2-1): ``eps^(a2-1)`` in the printed form, else 0.
        packed: the fields above stacked as the kernel's parameter block, ``(N, 12, 6)`` in
            the order of :data:`aero_pin.kernels.channel_laws.NFTSMC_ROWS`.
    """

    nu: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    a1m1: np.ndarray
    a2m1: np.ndarray
    alpha: np.ndarray
    eta_over_k: np.ndarray
    zeta_nu_over_k: np.ndarray
    c_eq0: np.ndarray
    c_eq1: np.ndarray
    floor: np.ndarray
    d_floor: np.ndarray
    packed: np.ndarray


class NFTSMC(SlidingModeController[NFTSMCState]):
    """NFTSMC with the improved reaching law, in the ``standard`` or the ``printed`` form.

    Args:
        gains: the gains (default: the paper's Table 2), or their fields as a table.
        form: ``"standard"`` (non-singular, the default) or ``"printed"`` (eq. 27 with the
            eps floor on |e_dot|).

    Raises:
        UnknownNameError: ``form`` is not one of :data:`FORMS`.
    """

    gains_type = NFTSMCGains

    def __init__(
        self, gains: NFTSMCGains | Mapping[str, Any] | None = None, form: str = "standard"
    ) -> None:
        if form not in FORMS:
            raise UnknownNameError(f"unknown NFTSMC form {form!r}; valid forms: {', '.join(FORMS)}")
        self.gains = self.gains_from(gains, NFTSMCGains.paper_table2())
        self.form = form
        self.name = "nftsmc" if form == "standard" else "nftsmc-printed"
        self._printed = form == "printed"
        self.law_code = (
            channel_laws.NFTSMC_PRINTED if self._printed else channel_laws.NFTSMC_STANDARD
        )

    def __repr__(self) -> str:
        return f"NFTSMC(form={self.form!r})"

    def sliding_variable(self, e: np.ndarray, e_dot: np.ndarray) -> np.ndarray:
        """Surface (25): ``s = e + k1 sig^a1(e) + k2 sig^a2(e_dot)`` [m|rad]."""
        gn = self.gains
        return (
            e
            + gn.k1 * np.power(np.abs(e), gn.a1) * np.sign(e)
            + gn.k2 * np.power(np.abs(e_dot), gn.a2) * np.sign(e_dot)
        )

    def init_state(self, e0: np.ndarray, e_dot0: np.ndarray) -> NFTSMCState:
        """s0 from (25), nu = max(sigma |s0|^(1-alpha), NU_FLOOR), and the tiled gains."""
        e0 = as_batch("e0", e0)
        e_dot0 = as_batch("e_dot0", e_dot0)
        gn = self.gains
        n = e0.shape[0]
        s0 = self.sliding_variable(e0, e_dot0)
        s0.setflags(write=False)
        nu = tile(nu_from_s0(s0, alpha=gn.alpha, sigma=gn.sigma), n)
        k2a2 = gn.k2 * gn.a2
        d_floor = gn.eps ** (gn.a2 - 1.0) if self._printed else np.zeros_like(gn.a2)
        fields = {
            "nu": nu,
            "k1": tile(gn.k1, n),
            "k2": tile(gn.k2, n),
            "a1m1": tile(gn.a1 - 1.0, n),
            "a2m1": tile(gn.a2 - 1.0, n),
            "alpha": tile(gn.alpha, n),
            "eta_over_k": tile(gn.eta / gn.k, n),
            "zeta_nu_over_k": tile(gn.zeta / gn.k * nu, n),
            "c_eq0": tile(1.0 / k2a2, n),
            "c_eq1": tile(gn.k1 * gn.a1 / k2a2, n),
            "floor": tile(np.full(6, _TINY), n),
            "d_floor": tile(d_floor, n),
        }
        packed = np.stack([fields[name] for name in channel_laws.NFTSMC_ROWS], axis=1)
        packed.setflags(write=False)
        return NFTSMCState(s0=s0, packed=packed, **fields)

    def kernel_law_code(self) -> int | None:
        """This law's kernel code, unless a subclass replaces :meth:`compute`."""
        return None if overrides(self, NFTSMC, ("compute",)) else self.law_code

    def compute(
        self,
        state: NFTSMCState,
        e: np.ndarray,
        e_dot: np.ndarray,
        xdd_ref: np.ndarray,
        f: np.ndarray,
        g: np.ndarray,
        gamma_hat: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Law (27) in the chosen form; returns ``(u, s)``, both ``(N, 6)``.

        See :meth:`SlidingModeController.compute` for the arguments and the module docstring for the
        formulas.
        """
        return compiled_law(self.law_code, state.packed, e, e_dot, xdd_ref, f, g, gamma_hat)

    def reaching_time_formula(self, state: ControllerState) -> np.ndarray:
        """Corrected closed form of law (10) from s0 [s], ``(N, 6)`` (docs/design.md 3.9).

        The printed form makes s obey (10) exactly (while |e_dot| >= eps, under perfect
        compensation), so this is its reaching time. The standard form reaches at the rate
        of (10) times k2 a2 |e_dot|^(a2-1), so for it this is a reference, not a prediction.
        """
        gn = self.gains
        return reaching_time(
            state.s0, k=gn.k, alpha=gn.alpha, eta=gn.eta, zeta=gn.zeta, sigma=gn.sigma
        )
