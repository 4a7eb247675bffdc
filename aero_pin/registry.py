"""The one registry idiom: a part kind's named constructors in a dict, looked up here.

Plants (:data:`aero_pin.plants.factory.PLANTS`), controllers
(:data:`aero_pin.control.CONTROLLERS`), observers (:data:`aero_pin.observers.OBSERVERS`) and
feed-forwards (:data:`aero_pin.control.feedforward.FEEDFORWARDS`) are each a
``dict[str, constructor]``: the keys are the names the command line and the run spec accept
(in their order), the values build the part. A user's own part is not registered (no module
state changes at run time); it enters a run spec by its import path
(:func:`aero_pin.sim.spec.import_by_path`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TypeVar

from aero_pin.exceptions import UnknownNameError

T = TypeVar("T")


def lookup(registry: Mapping[str, T], name: object, kind: str, plural: str | None = None) -> T:
    """The constructor registered as ``name``.

    Args:
        registry: name -> constructor.
        name: the name asked for.
        kind: what the registry holds, for the message (``"plant"``).
        plural: its plural (default ``kind + "s"``).

    Raises:
        UnknownNameError: "unknown plant 'x'; valid plants: paper, rigid-lumped, ...".
    """
    if isinstance(name, str) and name in registry:
        return registry[name]
    raise UnknownNameError(
        f"unknown {kind} {name!r}; valid {plural or kind + 's'}: {', '.join(registry)}"
    )
