"""The disturbance-observer interface shared by every observer.

An observer estimates the lumped uncertainty gamma of the nominal channel model

    xdd = f + g u + gamma          (N, 6) arrays, channels CHANNELS

from samples at the control rate. Timing (sampled data, zero-order hold): at sample k the
observer is given the measured velocity ``x2_k``, the input ``u_{k-1}`` that was held over
``[t_{k-1}, t_k]``, ``f_k = f(x_k)`` and the run's :class:`~aero_pin.timing.Timing` (its
``dt_s`` is ``t_k - t_{k-1}``); it returns ``gamma_hat_k``, which the controller uses to
compute ``u_k``. The built-in observers are continuous-time designs discretised at the
period they are given, so they declare no timing of their own (``timing = None``); a user's
observer designed for one period declares it, and the loop refuses to run it at another.

The estimate at t_0 is exactly zero for every observer (:meth:`Observer.initial_estimate`):
the observers are initialised so that their first estimates continue from zero, otherwise
the known drift (gravity, -9.8 m/s^2 on z) would show as a fake disturbance (docs/design.md
3.7).

Per-step calls do no shape checking (speed); :meth:`Observer.init_state` checks the shapes
once.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np

from aero_pin.arrays import batch_arrays
from aero_pin.compiled_form import overrides
from aero_pin.exceptions import ConfigError, DimensionError
from aero_pin.kernels.observers import observer_batch
from aero_pin.params import CHANNELS
from aero_pin.timing import Timing, require_timing

N_CHANNELS = len(CHANNELS)


class Observer(ABC):
    """A disturbance observer for ``xdd = f + g u + gamma`` on the six channels.

    Subclasses are frozen dataclasses holding only constants; the evolving quantities live in
    the state object returned by :meth:`init_state` and :meth:`step` (a small NamedTuple of
    arrays), so one observer instance can run any number of simulations.
    """

    name: str = "observer"
    """The registry name (``make_observer(name)``)."""

    timing: Timing | None = None
    """The run timing the observer was built for; None (the built-ins) for an observer
    discretised at whatever period each :meth:`step` is given."""

    @classmethod
    def from_options(cls, **options: Any) -> Observer:
        """The observer built from keyword ``options`` (its dataclass fields), as
        ``make_observer`` and a run spec give them.

        Raises:
            ConfigError: an unknown option (the valid ones are listed), or a bad value.
        """
        valid: set[str] = {f.name for f in fields(cls) if f.init} if is_dataclass(cls) else set()
        unknown = sorted(set(options) - valid)
        if unknown:
            listed = ", ".join(sorted(valid)) or "none"
            raise ConfigError(f"unknown {cls.name} option(s) {unknown}; valid options: {listed}")
        return cls(**options)

    @abstractmethod
    def init_state(self, x2_0: np.ndarray, f_0: np.ndarray, g: np.ndarray) -> Any:
        """The state at t_0.

        Args:
            x2_0: measured velocity at t_0, shape (N, 6) [m/s, rad/s].
            f_0: nominal drift f(x_0), shape (N, 6) [m/s^2, rad/s^2].
            g: input gains, shape (6,) ([1/kg] on x, y, z; [1/(kg m^2)] on the angles).
        """

    @abstractmethod
    def step(
        self,
        state: Any,
        x2: np.ndarray,
        u_prev: np.ndarray,
        f: np.ndarray,
        g: np.ndarray,
        timing: Timing,
    ) -> tuple[Any, np.ndarray]:
        """Advance to sample k and return ``(state_k, gamma_hat_k)``.

        Args:
            state: the state at sample k - 1.
            x2: measured velocity x2_k, shape (N, 6) [m/s, rad/s].
            u_prev: input u_{k-1} held over [t_{k-1}, t_k], shape (N, 6) [N, N m].
            f: nominal drift f(x_k), shape (N, 6) [m/s^2, rad/s^2].
            g: input gains, shape (6,).
            timing: the run's timing; ``timing.dt_s`` = t_k - t_{k-1} [s].

        Returns:
            The new state and gamma_hat_k, shape (N, 6) [m/s^2, rad/s^2].
        """

    def kernel_form(
        self, state: Any, timing: Timing, n_batch: int
    ) -> tuple[int, np.ndarray, np.ndarray] | None:
        """How the compiled loops run this observer: ``(kernel code, constants, packed
        state (N, rows, 6))`` (:mod:`aero_pin.kernels.observers`), or None when they call
        :meth:`step` (the default: a user's observer needs nothing more)."""
        return None

    def initial_estimate(self, state: Any) -> np.ndarray:
        """The estimate at t_0: exactly zero, shape (N, 6) [m/s^2, rad/s^2]."""
        return np.zeros((batch_size(state), N_CHANNELS))


def batch_size(state: Any) -> int:
    """N of a state: the leading axis of its first array field."""
    for value in state:
        if isinstance(value, np.ndarray) and value.ndim == 2:
            return value.shape[0]
        if isinstance(value, tuple):
            return batch_size(value)
    raise DimensionError(f"cannot find an (N, 6) array in state {type(state).__name__}")


def check_init_inputs(
    x2_0: np.ndarray, f_0: np.ndarray, g: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three init arrays as float64, after checking (N, 6), (N, 6) and (6,)."""
    x2_0 = np.asarray(x2_0, dtype=float)
    f_0 = np.asarray(f_0, dtype=float)
    g = np.asarray(g, dtype=float)
    if x2_0.ndim != 2 or x2_0.shape[1] != N_CHANNELS:
        raise DimensionError(f"x2_0 has shape {x2_0.shape}; an observer needs (N, {N_CHANNELS})")
    if f_0.shape != x2_0.shape:
        raise DimensionError(f"f_0 has shape {f_0.shape}; it must match x2_0 {x2_0.shape}")
    if g.shape != (N_CHANNELS,):
        raise DimensionError(f"g has shape {g.shape}; an observer needs ({N_CHANNELS},)")
    return x2_0, f_0, g


class CompiledObserver(Observer):
    """An observer whose step is a compiled kernel (:mod:`aero_pin.kernels.observers`).

    Subclasses give ``kernel_code``, :meth:`_build_constants` and the packing of their state
    into the kernel's ``(N, rows, 6)`` block (:meth:`pack_state`, :meth:`unpack_state`);
    :meth:`step` is then the kernel, and the compiled closed loop runs the same kernel on the
    packed block directly. Subclasses keep a ``_cache`` dict for the constants.
    """

    kernel_code: int
    _cache: dict[float, np.ndarray]
    """The kernel's constants per dt_s [s] (each subclass's own field)."""

    @abstractmethod
    def _build_constants(self, dt_s: float) -> np.ndarray:
        """The kernel's constant vector at sample time ``dt_s`` [s] (already checked)."""

    @abstractmethod
    def pack_state(self, state: Any) -> np.ndarray:
        """``state`` as a new ``(N, rows, 6)`` float64 block (the kernel's layout)."""

    @abstractmethod
    def unpack_state(self, block: np.ndarray) -> Any:
        """The state held in ``block`` (views into it)."""

    def kernel_constants(self, timing: Timing) -> np.ndarray:
        """The kernel's constant vector at the period ``timing.dt_s`` [s], read-only, cached
        per period.

        Raises:
            ConfigError: ``timing`` is not a :class:`~aero_pin.timing.Timing`.
        """
        dt_s = require_timing(timing, f"observer {self.name!r}").dt_s
        consts = self._cache.get(dt_s)
        if consts is None:
            consts = np.asarray(self._build_constants(dt_s), dtype=float)
            consts.setflags(write=False)
            self._cache[dt_s] = consts
        return consts

    def kernel_form(self, state: Any, timing: Timing, n_batch: int):
        """``(kernel_code, constants, packed state)``: the step is the kernel, unless a
        subclass replaces :meth:`step` (then None: the loop calls it)."""
        if overrides(self, CompiledObserver, ("step",)):
            return None
        return self.kernel_code, self.kernel_constants(timing), self.pack_state(state)

    def step(self, state, x2, u_prev, f, g, timing):
        block = self.pack_state(state)
        named = {"x2": x2, "u_prev": u_prev, "f": f, "g": g}
        signals = batch_arrays("observer", block.shape[0], named)
        gamma_hat = observer_batch(self.kernel_code, self.kernel_constants(timing), block, *signals)
        return self.unpack_state(block), gamma_hat
