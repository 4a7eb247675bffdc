"""Controllers of the paper's channel model: the NFTSMC (two forms) and the SMC baseline.

``make_controller(name)`` builds one from its CLI name: ``nftsmc`` (the standard
non-singular form, the default), ``nftsmc-printed`` (eq. 27 with the eps floor) or ``smc``.
"""

from __future__ import annotations

from aero_pin.control.base import Controller, ControllerState, SlidingModeController
from aero_pin.control.gains import NFTSMCGains, SMCGains
from aero_pin.control.nftsmc import FORMS, NFTSMC, NFTSMCState
from aero_pin.control.smc import SMC, SMCState
from aero_pin.exceptions import UnknownNameError

CONTROLLER_NAMES = ("nftsmc", "nftsmc-printed", "smc")
"""Names accepted by :func:`make_controller`."""


def make_controller(name: str, gains: NFTSMCGains | SMCGains | None = None) -> Controller:
    """The controller called ``name`` (one of :data:`CONTROLLER_NAMES`), with ``gains``.

    Raises:
        UnknownNameError: unknown name (the message lists the valid ones).
        TypeError: ``gains`` are of the other controller's type.
    """
    if name not in CONTROLLER_NAMES:
        raise UnknownNameError(
            f"unknown controller {name!r}; valid controllers: {', '.join(CONTROLLER_NAMES)}"
        )
    expected = SMCGains if name == "smc" else NFTSMCGains
    if name == "smc" and (gains is None or isinstance(gains, SMCGains)):
        return SMC(gains)
    if name != "smc" and (gains is None or isinstance(gains, NFTSMCGains)):
        return NFTSMC(gains, form="standard" if name == "nftsmc" else "printed")
    raise TypeError(f"controller {name!r} takes {expected.__name__}, got {type(gains).__name__}")


__all__ = [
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
    "make_controller",
]
