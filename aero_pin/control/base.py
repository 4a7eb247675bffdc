"""The controller interfaces: :class:`Controller` (what any controller gives the loop) and
:class:`SlidingModeController` (the family of the NFTSMC and the SMC baseline).

Every controller acts on the nominal channel model ``xdd = f + g u + gamma`` of the six
channels (x, y, z, phi, theta, psi), with the tracking error ``e = x_d - x``,
``e_dot = xd_dot - x_dot`` (eq. 24). Arrays carry a leading batch axis: ``(N, 6)``. The same
controller flies the ``paper`` plant directly and the rotorcraft plants through the cascade
(:mod:`aero_pin.control.cascade`), which turns its U1, U2, U3 into thrust and tilt.

A user's controller needs a ``name`` and one method, :meth:`Controller.control`::

    class PD(Controller):
        name = "pd"
        def control(self, state, e, e_dot, xdd_ref, f, g, gamma_hat):
            return (xdd_ref - f - gamma_hat + 4.0 * e + 4.0 * e_dot) / g

A controller is pure. :meth:`Controller.init_state` turns the initial error into an
immutable state (for the sliding-mode family, the initial sliding variable s0, with the
gains tiled to the batch shape once: on small arrays numpy's broadcasting path costs two to
four times a same-shape operation). :meth:`Controller.compute` maps
``(state, e_k, e_dot_k, ...)`` to ``(u_k, s_k)`` and never changes the state.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Generic, TypeVar

import numpy as np

from aero_pin.arrays import batch_arrays
from aero_pin.exceptions import ConfigError, DimensionError, InputTypeError
from aero_pin.params import CHANNELS
from aero_pin.timing import Timing

N_CHANNELS = len(CHANNELS)


def as_batch(name: str, array: np.ndarray) -> np.ndarray:
    """``array`` as float64 of shape ``(N, 6)``; raises DimensionError otherwise."""
    out = np.asarray(array, dtype=float)
    if out.ndim != 2 or out.shape[1] != N_CHANNELS:
        raise DimensionError(
            f"{name} has shape {out.shape}; need (N, {N_CHANNELS}): a batch axis, then the "
            f"channels {', '.join(CHANNELS)}"
        )
    return out


def compiled_law(law_code: int, packed: np.ndarray, e, e_dot, xdd_ref, f, g, gamma_hat):
    """``(u, s)`` of the built-in law ``law_code``
    (:func:`aero_pin.kernels.channel_laws.law_batch`) with the parameter blocks ``packed``
    (N, rows, 6), after checking that the signals are ``(N, 6)`` and ``g`` is ``(6,)`` (the
    kernel indexes rows unchecked): the ``compute`` of the NFTSMC and the SMC."""
    from aero_pin.kernels import channel_laws  # numba: loaded with the built-in laws only

    signals = batch_arrays(
        "controller",
        packed.shape[0],
        {"e": e, "e_dot": e_dot, "xdd_ref": xdd_ref, "f": f, "g": g, "gamma_hat": gamma_hat},
    )
    return channel_laws.law_batch(law_code, packed, *signals)


def tile(values: np.ndarray, n: int) -> np.ndarray:
    """Per-channel ``values`` (6,) as a contiguous read-only ``(n, 6)`` array."""
    out = np.ascontiguousarray(np.broadcast_to(np.asarray(values, dtype=float), (n, N_CHANNELS)))
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class ControllerState:
    """What a controller fixes at the start of a run.

    Attributes:
        s0: the initial sliding variable, shape ``(N, 6)`` [m|rad] for the NFTSMC surface,
            [m/s | rad/s] for the linear SMC surface.
    """

    s0: np.ndarray

    @property
    def batch_size(self) -> int:
        """N, the number of batch members."""
        return self.s0.shape[0]


class Controller(ABC):
    """Any controller of the six channels of ``xdd = f + g u + gamma``.

    Subclasses give ``name`` and :meth:`control`; :meth:`init_state` (default: no state) and
    :meth:`compute` (default: :meth:`control` and a zero sliding variable) may be overridden.
    """

    name: str
    """Short name (``nftsmc``, ``smc``, or a user's own)."""

    has_sliding_variable = False
    """True for the sliding-mode family (its s is logged and scored); False otherwise."""

    timing: Timing | None = None
    """The run timing the controller was built for; None (the default) for a controller
    without a period of its own, such as every continuous-time law here. A user's discrete
    controller sets it, and the loop refuses to run it at another period."""

    def init_state(self, e0: np.ndarray, e_dot0: np.ndarray):
        """The state of a run starting at error ``e0`` [m|rad], ``e_dot0`` [m/s | rad/s], both
        ``(N, 6)``; the default checks the shapes and keeps nothing."""
        as_batch("e0", e0)
        as_batch("e_dot0", e_dot0)
        return None

    @abstractmethod
    def control(
        self,
        state,
        e: np.ndarray,
        e_dot: np.ndarray,
        xdd_ref: np.ndarray,
        f: np.ndarray,
        g: np.ndarray,
        gamma_hat: np.ndarray,
    ) -> np.ndarray:
        """The virtual inputs at one sample, ``(N, 6)``: U1, U2, U3 [N] and the body torques
        [N m] (arguments as in :meth:`compute`)."""

    def compute(self, state, e, e_dot, xdd_ref, f, g, gamma_hat):
        """``(u, s)``: :meth:`control`'s inputs and, outside the sliding-mode family, zeros
        for the sliding variable (logged, never scored)."""
        return self.control(state, e, e_dot, xdd_ref, f, g, gamma_hat), np.zeros_like(e)

    def kernel_law_code(self) -> int | None:
        """The code of the channel-law kernel (:mod:`aero_pin.kernels.channel_laws`) this
        controller's :meth:`compute` is, which the compiled loops then run on its packed
        state; None (the default) when the loops must call :meth:`compute`."""
        return None


StateT = TypeVar("StateT", bound=ControllerState)
"""The state type of one sliding-mode controller."""


class SlidingModeController(Controller, Generic[StateT]):
    """A sliding mode controller: a sliding variable, a law, a closed-form reaching time.

    Subclasses name their gains class in ``gains_type``; :meth:`gains_from` is the one place
    a gains argument (an object, its fields as a table, or None) is turned into gains.
    Generic in its state: ``SMC`` is a ``SlidingModeController[SMCState]``.
    """

    has_sliding_variable = True

    gains: Any
    """The controller's gains, a :attr:`gains_type`."""

    gains_type: ClassVar[type]
    """The gains dataclass this family takes (:class:`~aero_pin.control.gains.NFTSMCGains`,
    :class:`~aero_pin.control.gains.SMCGains`)."""

    @classmethod
    def gains_from(cls, gains: Any, default: Any) -> Any:
        """``gains`` as a :attr:`gains_type`: ``default`` for None, the object itself, or built
        from its fields (a table, as a run spec stores them).

        Raises:
            InputTypeError: gains of another type (naming both types).
            ConfigError: a table with unknown or missing fields.
        """
        if gains is None:
            return default
        if isinstance(gains, Mapping):
            try:
                return cls.gains_type(**gains)
            except TypeError as exc:
                raise ConfigError(
                    f"{cls.__name__}: bad {cls.gains_type.__name__} fields {dict(gains)!r}: {exc}"
                ) from None
        if not isinstance(gains, cls.gains_type):
            raise InputTypeError(
                f"{cls.__name__} takes {cls.gains_type.__name__}, got {type(gains).__name__}"
            )
        return gains

    @abstractmethod
    def sliding_variable(self, e: np.ndarray, e_dot: np.ndarray) -> np.ndarray:
        """The sliding variable s(e, e_dot), shape ``(N, 6)``."""

    @abstractmethod
    def init_state(self, e0: np.ndarray, e_dot0: np.ndarray) -> StateT:
        """The state of a run starting at error ``e0`` [m|rad], ``e_dot0`` [m/s | rad/s].

        Both have shape ``(N, 6)``; raises DimensionError otherwise.
        """

    def control(self, state, e, e_dot, xdd_ref, f, g, gamma_hat) -> np.ndarray:
        """The virtual inputs of :meth:`compute`."""
        return self.compute(state, e, e_dot, xdd_ref, f, g, gamma_hat)[0]

    @abstractmethod
    def compute(
        self,
        state: StateT,
        e: np.ndarray,
        e_dot: np.ndarray,
        xdd_ref: np.ndarray,
        f: np.ndarray,
        g: np.ndarray,
        gamma_hat: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The input and the sliding variable at one sample.

        Args:
            state: from :meth:`init_state` (same N).
            e, e_dot: tracking error [m|rad] and its rate [m/s | rad/s], ``(N, 6)``.
            xdd_ref: reference acceleration [m/s^2 | rad/s^2], ``(N, 6)``.
            f: known drift [m/s^2 | rad/s^2], ``(N, 6)``.
            g: known input gains (1/m_T [1/kg] x3, 1/I [1/(kg m^2)] x3), ``(6,)``.
            gamma_hat: the observer's estimate of gamma [m/s^2 | rad/s^2], ``(N, 6)``.

        Returns:
            ``(u, s)``: u ``(N, 6)`` the virtual inputs (U1, U2, U3 [N], torques [N m]);
            s ``(N, 6)`` the sliding variable, for reaching-time metrics.

        Raises:
            DimensionError: an argument's shape does not match the state's batch.
        """

    @abstractmethod
    def reaching_time_formula(self, state: ControllerState) -> np.ndarray:
        """The reaching law's closed-form time from s0 to the surface [s], ``(N, 6)``."""
