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

from dataclasses import fields, is_dataclass
from typing import Any

from aero_pin.exceptions import ConfigError, UnknownNameError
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

OBSERVERS: dict[str, type[Observer]] = {
    "fto": FiniteTimeObserver,
    "reduced": ReducedObserver,
    "dob": LinearDOB,
    "none": NoObserver,
}
"""Observer classes by registry name."""


def observer_names() -> tuple[str, ...]:
    """The valid observer names."""
    return tuple(OBSERVERS)


def make_observer(name: str, **options: Any) -> Observer:
    """The observer called ``name``, built with ``options``.

    Raises:
        UnknownNameError: ``name`` is not one of :func:`observer_names` (listed).
        ConfigError: an option is unknown (the valid ones are listed) or out of range.
    """
    cls = OBSERVERS.get(name)
    if cls is None:
        valid = ", ".join(repr(n) for n in OBSERVERS)
        raise UnknownNameError(f"unknown observer {name!r}; valid observers: {valid}")
    if cls is FiniteTimeObserver:
        return FiniteTimeObserver.from_options(**options)
    valid_options: set[str] = (
        {f.name for f in fields(cls) if f.init} if is_dataclass(cls) else set()
    )
    unknown = sorted(set(options) - valid_options)
    if unknown:
        listed = ", ".join(sorted(valid_options)) or "none"
        raise ConfigError(f"unknown {name} option(s) {unknown}; valid options: {listed}")
    return cls(**options)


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
    "make_observer",
    "nonrecursive_gains",
    "observer_names",
    "printed_eq20_bound_s",
    "settling_bound_s",
]
