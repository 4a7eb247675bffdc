"""aero_pin: analysis toolkit for aerial manipulators (a multirotor carrying a robot arm).

Start with ``load_robot()`` (the default hexarotor with its 2-DOF arm in Pinocchio) and
``aero_pin.coupling`` (the arm's exact reaction on the airframe).

``import aero_pin`` is light: the robot names below are imported from ``aero_pin.robot``
(and so Pinocchio) on first use (PEP 562), so that ``aero-pin --help`` starts at once.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

_LAZY = {
    "AerialRobot": "aero_pin.robot",
    "load_borinot": "aero_pin.robot",
    "load_robot": "aero_pin.robot",
}
"""Names this package exports without importing them: name -> module that defines it."""

if TYPE_CHECKING:
    from aero_pin.robot import AerialRobot, load_borinot, load_robot


def __getattr__(name: str) -> object:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups do not come here
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


__all__ = ["AerialRobot", "__version__", "load_borinot", "load_robot"]
