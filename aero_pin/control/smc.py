"""Conventional sliding mode control, the paper's baseline (Section 5.2, its ref. [34]).

Per channel, on ``xdd = f + g u + gamma`` with ``e = x_d - x``:

- linear surface ``s = c e + e_dot`` [m/s | rad/s]
- constant plus proportional reaching law ``s_dot = -eps_sw sign(s) - k_p s``
- control ``u = (1/g) [xdd_ref - f - gamma_hat + c e_dot + eps_sw sign(s) + k_p s]``

Since ``s_dot = c e_dot + xdd_ref - f - g u - gamma``, this u gives
``s_dot = -eps_sw sign(s) - k_p s + gamma_hat - gamma``: the law exactly under perfect
compensation, and robust to a residual ``|gamma - gamma_hat| < eps_sw``. ``sign(0) = 0``.
The baseline uses the same observer estimate as the NFTSMC, so a comparison isolates the
surface and the reaching law.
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
from aero_pin.control.gains import SMCGains
from aero_pin.kernels import channel_laws


@dataclass(frozen=True)
class SMCState(ControllerState):
    """Run state of :class:`SMC`: s0 and the gains tiled to ``(N, 6)``.

    Attributes:
        s0: initial sliding variable [m/s | rad/s], ``(N, 6)``.
        c: surface slope [1/s].
        eps_sw: switching gain [m/s^2 | rad/s^2].
        k_p: proportional reaching gain [1/s].
        packed: c, eps_sw, k_p stacked as the kernel's parameter block, ``(N, 3, 6)``.
    """

    c: np.ndarray
    eps_sw: np.ndarray
    k_p: np.ndarray
    packed: np.ndarray


class SMC(SlidingModeController[SMCState]):
    """The conventional SMC baseline.

    Args:
        gains: the gains (default: :class:`SMCGains`'s documented defaults), or their fields
            as a table.
    """

    name = "smc"
    law_code = channel_laws.SMC
    gains_type = SMCGains

    def __init__(self, gains: SMCGains | Mapping[str, Any] | None = None) -> None:
        self.gains = self.gains_from(gains, SMCGains())

    def __repr__(self) -> str:
        return "SMC()"

    def sliding_variable(self, e: np.ndarray, e_dot: np.ndarray) -> np.ndarray:
        """``s = c e + e_dot`` [m/s | rad/s]."""
        return self.gains.c * e + e_dot

    def init_state(self, e0: np.ndarray, e_dot0: np.ndarray) -> SMCState:
        """s0 and the tiled gains; e0, e_dot0 of shape ``(N, 6)``."""
        e0 = as_batch("e0", e0)
        e_dot0 = as_batch("e_dot0", e_dot0)
        n = e0.shape[0]
        s0 = self.sliding_variable(e0, e_dot0)
        s0.setflags(write=False)
        gn = self.gains
        fields = {"c": tile(gn.c, n), "eps_sw": tile(gn.eps_sw, n), "k_p": tile(gn.k_p, n)}
        packed = np.stack([fields[name] for name in channel_laws.SMC_ROWS], axis=1)
        packed.setflags(write=False)
        return SMCState(s0=s0, packed=packed, **fields)

    def kernel_law_code(self) -> int | None:
        """This law's kernel code, unless a subclass replaces :meth:`compute`."""
        return None if overrides(self, SMC, ("compute",)) else self.law_code

    def compute(
        self,
        state: SMCState,
        e: np.ndarray,
        e_dot: np.ndarray,
        xdd_ref: np.ndarray,
        f: np.ndarray,
        g: np.ndarray,
        gamma_hat: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``u = (1/g) [xdd_ref - f - gamma_hat + c e_dot + eps_sw sign(s) + k_p s]``; ``(u, s)``.

        See :meth:`SlidingModeController.compute` for the arguments.
        """
        return compiled_law(self.law_code, state.packed, e, e_dot, xdd_ref, f, g, gamma_hat)

    def reaching_time_formula(self, state: ControllerState) -> np.ndarray:
        """Time for ``s_dot = -eps_sw sign(s) - k_p s`` to reach 0 from s0 [s], ``(N, 6)``.

        ``t_r = ln(1 + k_p |s0| / eps_sw) / k_p``.
        """
        gn = self.gains
        return np.log1p(gn.k_p * np.abs(state.s0) / gn.eps_sw) / gn.k_p
