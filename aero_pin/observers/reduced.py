"""The differentiator-only ("reduced") observer the finite-time observer collapses to.

With X_e_til = 0 (docs/design.md 3.7) the finite-time observer is
``gamma_hat = z_1 - l1 X2_hat - F``: a differentiator estimate of the velocity's rate minus
what the model explains. Without the observer layer (16), and with l1 = 0 in (14), that is

    gamma_hat = d(X2)/dt_hat - F - G u_prev

where ``u_prev`` is the input held over the last interval, in one of two forms:

- ``"collapsed"`` (default): the differentiator is fed ``y = X2 - S``,
  ``S_k = S_{k-1} + tau G u_{k-1}`` (the exact integral of the held input term), so
  ``d(X2)/dt_hat = z_1 + G u_prev`` and ``gamma_hat = z_1 - F``. This is exactly the
  finite-time observer with l1 = 0 and its layer (16) removed; its differentiated signal,
  like the FTO's X_e, has rate ``F + gamma``, free of the input.
- ``"direct"``: the differentiator is fed X2 itself, ``gamma_hat = z_1 - F - G u_prev``.
  X2's rate jumps by ``G (u_k - u_{k-1})`` at every sample, which breaks the
  differentiator's Lipschitz assumption, so a chattering input shows up in the estimate.
  On the first step the derivative estimate is moved to ``F_0 + G u_0``, the value implied
  by gamma = 0 (u_0 is not known at ``init_state``), so the estimate starts from zero.

Both start at gamma_hat(0) = 0 (z_1 = F(0) for gamma = 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from aero_pin.exceptions import UnknownNameError
from aero_pin.kernels import observers as kernels
from aero_pin.observers.base import CompiledObserver, check_init_inputs
from aero_pin.observers.differentiator import (
    DEFAULT_LIPSCHITZ,
    DEFAULT_ORDER,
    DifferentiatorState,
    LevantDifferentiator,
)

FORMS = ("collapsed", "direct")
"""The two forms of the reduced observer (module docstring)."""


class ReducedState(NamedTuple):
    """Reduced-observer state at sample k.

    Attributes:
        input_integral: S = int G u dt, (N, 6) [m/s, rad/s] (zeros in the direct form).
        diff: the differentiator's state (``diff.z[1]`` estimates the fed signal's rate).
        started: False until the first step (used by the direct form).
    """

    input_integral: np.ndarray
    diff: DifferentiatorState
    started: bool


@dataclass(frozen=True)
class ReducedObserver(CompiledObserver):
    """Levant differentiator on the velocity, minus the nominal model (module docstring).

    Attributes:
        order: differentiator order, 1..5.
        lipschitz: its Lipschitz constant L [m/s^(order+2)] (rad on the angle channels).
        form: ``"collapsed"`` (default) or ``"direct"``.
    """

    order: int = DEFAULT_ORDER
    lipschitz: float = DEFAULT_LIPSCHITZ
    form: str = "collapsed"
    name = "reduced"
    kernel_code = kernels.REDUCED
    _diff: LevantDifferentiator = field(init=False, repr=False, compare=False)
    _cache: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.form not in FORMS:
            raise UnknownNameError(
                f"unknown reduced-observer form {self.form!r}; valid forms: "
                + ", ".join(repr(f) for f in FORMS)
            )
        object.__setattr__(self, "_diff", LevantDifferentiator(self.order, self.lipschitz))
        object.__setattr__(self, "_cache", {})

    @property
    def differentiator(self) -> LevantDifferentiator:
        """The Levant differentiator applied to the velocity."""
        return self._diff

    def init_state(self, x2_0: np.ndarray, f_0: np.ndarray, g: np.ndarray) -> ReducedState:
        x2_0, f_0, _ = check_init_inputs(x2_0, f_0, g)
        return ReducedState(np.zeros_like(x2_0), self._diff.init(x2_0, f_0), False)

    def _build_constants(self, dt_s: float) -> np.ndarray:
        own = [dt_s, float(self.form == "direct")]
        return np.concatenate([own, self._diff.kernel_constants(dt_s)])

    def pack_state(self, state: ReducedState) -> np.ndarray:
        integral = np.asarray(state.input_integral)
        n, channels = integral.shape
        block = np.empty((n, kernels.REDUCED_Z_ROW + self.order + 1, channels))
        block[:, 0] = integral
        block[:, 1] = float(state.started)
        block[:, 2] = state.diff.err
        block[:, kernels.REDUCED_Z_ROW :] = np.moveaxis(state.diff.z, 0, 1)
        return block

    def unpack_state(self, block: np.ndarray) -> ReducedState:
        z = np.moveaxis(block[:, kernels.REDUCED_Z_ROW :], 1, 0)
        started = bool(block[:, 1].all()) if block.size else False
        return ReducedState(block[:, 0], DifferentiatorState(z, block[:, 2]), started)
