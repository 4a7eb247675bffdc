"""Disturbance observers for ``xdd = f + g u + gamma``, and their registry.

``make_observer(name, **options)`` builds one by name:

- ``"fto"``: the paper's finite-time observer, corrected (:mod:`.fto`); options: the
  :class:`FTOGains` fields ``l1, l2, l3, l4, lambda1, lambda2`` (or ``gains=``), ``order``,
  ``lipschitz``, ``printed_eq22``.
- ``"reduced"``: the differentiator-only observer it collapses to (:mod:`.reduced`);
  options ``order``, ``lipschitz``, ``form``.
- ``"dob"``: a linear first-order disturbance observer (:mod:`.dob`); option
  ``bandwidth_rad_s``.
- ``"none"``: no estimate (:mod:`.none`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from aero_pin.observers.base import Observer
from aero_pin.observers.differentiator import (
    DEFAULT_LIPSCHITZ,
    DEFAULT_ORDER,
    DifferentiatorState,
    LevantDifferentiator,
    nonrecursive_gains,
)
from aero_pin.observers.dob import DEFAULT_BANDWIDTH_RAD_S, DOBState, LinearDOB
from aero_pin.observers.fto import (
    FiniteTimeObserver,
    FTOGains,
    FTOState,
    error_convergence_time_s,
    printed_eq20_bound_s,
    settling_bound_s,
)
from aero_pin.observers.none import NoObserver, NoObserverState
from aero_pin.observers.reduced import ReducedObserver, ReducedState
from aero_pin.registry import lookup

OBSERVERS: dict[str, Callable[..., Observer]] = {
    "fto": FiniteTimeObserver.from_options,
    "reduced": ReducedObserver.from_options,
    "dob": LinearDOB.from_options,
    "none": NoObserver.from_options,
}
"""The built-in observers by registry name: each constructor takes the observer's options as
keywords (module docstring)."""


def observer_names() -> tuple[str, ...]:
    """The valid observer names."""
    return tuple(OBSERVERS)


def make_observer(name: str, **options: Any) -> Observer:
    """The observer called ``name``, built with ``options``.

    Raises:
        UnknownNameError: ``name`` is not one of :func:`observer_names` (listed).
        ConfigError: an option is unknown (the valid ones are listed) or out of range.
    """
    return lookup(OBSERVERS, name, "observer")(**options)


def is_builtin_observer(observer: Observer) -> bool:
    """True when ``observer`` is exactly what :func:`make_observer` builds under its name (a
    subclass, even of a built-in class, is a user's observer: it may override ``step``)."""
    build = OBSERVERS.get(observer.name)
    return build is not None and type(observer) is type(build())


__all__ = [
    "DEFAULT_BANDWIDTH_RAD_S",
    "DEFAULT_LIPSCHITZ",
    "DEFAULT_ORDER",
    "OBSERVERS",
    "DOBState",
    "DifferentiatorState",
    "FTOGains",
    "FTOState",
    "FiniteTimeObserver",
    "LevantDifferentiator",
    "LinearDOB",
    "NoObserver",
    "NoObserverState",
    "Observer",
    "ReducedObserver",
    "ReducedState",
    "error_convergence_time_s",
    "is_builtin_observer",
    "make_observer",
    "nonrecursive_gains",
    "observer_names",
    "printed_eq20_bound_s",
    "settling_bound_s",
]
