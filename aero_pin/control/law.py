"""Control laws: how a plant's measured channels become the plant's input.

A :class:`ControlLaw` is what the closed loop calls once per sample. It returns the plant
input, the virtual inputs ``u`` the nominal model ``xdd = f + g u + gamma`` attributes to it
(what the observer is told was applied), and the sliding variables. :class:`ChannelLaw`
serves the paper plant, whose input *is* the six virtual inputs; the cascade for rotorcraft
plants lives in :mod:`aero_pin.control.cascade`.

A law declares the timing it was built for (``timing``, None for a law without a period)
and, through :meth:`ControlLaw.part_timings`, that of the parts it runs, so that the loop can
check every one against the run's before it starts.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, NamedTuple, TypeGuard

import numpy as np

from aero_pin.compiled_form import overrides
from aero_pin.control.base import Controller
from aero_pin.control.feedforward import FeedForward
from aero_pin.control.nftsmc import NFTSMC
from aero_pin.control.smc import SMC
from aero_pin.timing import Timing


class ControlLaw(ABC):
    """Measured channels, set-points and gamma_hat -> plant input."""

    name: str

    timing: Timing | None = None
    """The run timing the law was built for (None: the law has no period of its own)."""

    def part_timings(self) -> dict[str, Timing | None]:
        """What this law runs, described for an error message, and the timing each part was
        built for (None: no period). The default lists the law alone."""
        return {f"the control law {self.name!r}": self.timing}

    @abstractmethod
    def start(self, x1: np.ndarray, x2: np.ndarray, target: np.ndarray) -> Any:
        """The law's state at t = 0 from the measured channels and the set-points (N, 6)."""

    @abstractmethod
    def __call__(
        self,
        state: Any,
        x1: np.ndarray,
        x2: np.ndarray,
        target: np.ndarray,
        f: np.ndarray,
        g: np.ndarray,
        gamma_hat: np.ndarray,
    ) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
        """One sample: ``(state, plant_input, u_virtual, s)``, arrays (N, 6)."""

    def log_extra(self, state: Any, target: np.ndarray) -> dict[str, np.ndarray]:
        """Law-specific signals to log with the sample the law is about to compute from
        ``state``: name -> (N, m) array. The default logs nothing."""
        return {}

    def observer_input(self, state: Any, u_virtual: np.ndarray) -> np.ndarray:
        """What the observer is told the plant's input was, after the sample that returned
        ``state`` and ``u_virtual`` (N, 6). The default: ``u_virtual`` itself."""
        return u_virtual

    def kernel_form(self, state: Any) -> Any:
        """How the compiled loops run this law from its start ``state``, or None when they
        call it (the default: a user's law needs nothing more)."""
        return None


def has_kernel_law(controller: Controller) -> TypeGuard[NFTSMC | SMC]:
    """Whether ``controller``'s law is a kernel the compiled loops run: it says so itself
    (``kernel_law_code()`` is not None; a subclass that replaces ``compute`` says None)."""
    code = getattr(controller, "kernel_law_code", None)  # a duck-typed controller has none
    return code is not None and code() is not None


class ChannelKernel(NamedTuple):
    """A channel law's compiled form: the controller's kernel code and its packed state
    (N, rows, 6)."""

    law_code: int
    params: np.ndarray


class ChannelLaw(ControlLaw):
    """Each channel controlled directly: the plant input is the controller's u (paper plant),
    less the feed-forward ``w`` when one is given (the observer is told ``u``)."""

    def __init__(self, controller: Controller, feedforward: FeedForward | None = None) -> None:
        self.controller = controller
        self.feedforward = feedforward or FeedForward()
        self.name = controller.name
        self._zeros: np.ndarray | None = None

    def part_timings(self) -> dict[str, Timing | None]:
        """The law (no period), its controller and its feed-forward."""
        return super().part_timings() | inner_timings(self.controller, self.feedforward)

    def start(self, x1: np.ndarray, x2: np.ndarray, target: np.ndarray):
        self._zeros = np.zeros_like(x1)
        return self.controller.init_state(target - x1, -x2), 0

    def kernel_form(self, state) -> ChannelKernel | None:
        """The compiled form (:class:`ChannelKernel`), or None when this law has none: a
        controller without a kernel law, a feed-forward, or a subclass that replaces this
        class's sample."""
        if overrides(self, ChannelLaw, ("start", "__call__")) or not self.feedforward.adds_nothing:
            return None
        if not has_kernel_law(self.controller):
            return None
        return ChannelKernel(self.controller.law_code, state[0].packed)

    def __call__(self, state, x1, x2, target, f, g, gamma_hat):
        controller_state, k = state
        zeros = self._zeros if self._zeros.shape == x1.shape else np.zeros_like(x1)
        u, s = self.controller.compute(controller_state, target - x1, -x2, zeros, f, g, gamma_hat)
        w = self.feedforward(k, x1, x2)
        command = u if w is None else u - w
        return (controller_state, k + 1), command, u, s


def inner_timings(controller: Controller, feedforward: FeedForward) -> dict[str, Timing | None]:
    """The timings a law's controller and feed-forward declare, described."""
    return {
        # a duck-typed controller (not a Controller subclass) declares no period
        f"controller {controller.name!r}": getattr(controller, "timing", None),
        f"the {feedforward.name} feed-forward": feedforward.timing,
    }
