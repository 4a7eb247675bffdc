"""The null observer: no disturbance estimate (gamma_hat = 0 at every sample)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from aero_pin.compiled_form import overrides
from aero_pin.kernels import observers as observer_kernels
from aero_pin.observers.base import Observer, check_init_inputs
from aero_pin.timing import Timing


class NoObserverState(NamedTuple):
    """Holds the (read-only) zero estimate, shape (N, 6)."""

    zero: np.ndarray


@dataclass(frozen=True)
class NoObserver(Observer):
    """Null object: ``gamma_hat = 0`` [m/s^2, rad/s^2] always, at no cost."""

    name = "none"

    def init_state(self, x2_0: np.ndarray, f_0: np.ndarray, g: np.ndarray) -> NoObserverState:
        x2_0, _, _ = check_init_inputs(x2_0, f_0, g)
        zero = np.zeros_like(x2_0)
        zero.flags.writeable = False
        return NoObserverState(zero)

    def kernel_form(self, state: NoObserverState, timing: Timing, n_batch: int):
        """The kernels' no-observer stand-ins (gamma_hat = 0), unless a subclass replaces
        :meth:`step`."""
        if overrides(self, NoObserver, ("step",)):
            return None
        return observer_kernels.NONE, np.zeros(1), np.zeros((n_batch, 1, 6))

    def step(
        self,
        state: NoObserverState,
        x2: np.ndarray,
        u_prev: np.ndarray,
        f: np.ndarray,
        g: np.ndarray,
        timing: Timing,
    ) -> tuple[NoObserverState, np.ndarray]:
        # The same read-only array every step: a caller that writes into it gets an error.
        return state, state.zero
