"""Controllers of the paper's channel model: the NFTSMC (two forms) and the SMC baseline.

``make_controller(name)`` builds one from its CLI name: ``nftsmc`` (the standard
non-singular form, the default), ``nftsmc-printed`` (eq. 27 with the eps floor) or ``smc``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from functools import partial
from typing import Any, TypeGuard

from aero_pin.control.base import Controller, ControllerState, SlidingModeController
from aero_pin.control.gains import NFTSMCGains, SMCGains
from aero_pin.control.nftsmc import FORMS, NFTSMC, NFTSMCState
from aero_pin.control.smc import SMC, SMCState
from aero_pin.registry import lookup

CONTROLLERS: dict[str, Callable[..., SlidingModeController]] = {
    "nftsmc": partial(NFTSMC, form="standard"),
    "nftsmc-printed": partial(NFTSMC, form="printed"),
    "smc": SMC,
}
"""The built-in controllers by CLI name: each constructor takes ``gains`` (an object of the
family's ``gains_type``, its fields as a table, or None for the defaults)."""

CONTROLLER_NAMES = tuple(CONTROLLERS)
"""Names accepted by :func:`make_controller`."""


def make_controller(
    name: str, gains: NFTSMCGains | SMCGains | Mapping[str, Any] | None = None
) -> SlidingModeController:
    """The controller called ``name`` (one of :data:`CONTROLLER_NAMES`), with ``gains``.

    Raises:
        UnknownNameError: unknown name (the message lists the valid ones).
        InputTypeError: ``gains`` are of the other controller's type (a TypeError).
    """
    return lookup(CONTROLLERS, name, "controller")(gains=gains)


def is_builtin_controller(controller: Controller) -> TypeGuard[SlidingModeController]:
    """True when ``controller`` is exactly what :func:`make_controller` builds under its name
    (a subclass, even of a built-in class, is a user's controller: it may override the law)."""
    build = CONTROLLERS.get(controller.name)
    return build is not None and type(controller) is type(build())


__all__ = [
    "CONTROLLERS",
    "CONTROLLER_NAMES",
    "FORMS",
    "NFTSMC",
    "SMC",
    "Controller",
    "ControllerState",
    "NFTSMCGains",
    "NFTSMCState",
    "SMCGains",
    "SMCState",
    "SlidingModeController",
    "is_builtin_controller",
    "make_controller",
]
