"""The scenario tables of the vehicle's effects, read and written the same way for each."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import fields
from typing import Any, TypeVar

from aero_pin.exceptions import ConfigError

T = TypeVar("T")


def require_number(table: str, name: str, value: Any, positive: bool) -> None:
    """Refuse ``value`` unless it is a finite number ``> 0`` (``positive``) or ``>= 0``.

    Raises:
        ConfigError: "[table] name = value is not allowed: it must be > 0".
    """
    ok = (
        not isinstance(value, bool)
        and isinstance(value, int | float)
        and math.isfinite(value)
        and (value > 0 if positive else value >= 0)
    )
    if not ok:
        bound = "> 0" if positive else ">= 0"
        raise ConfigError(f"[{table}] {name} = {value!r} is not allowed: it must be {bound}")


def from_table(cls: type[T], name: str, table: Mapping[str, Any], needs: Sequence[str] = ()) -> T:
    """``cls`` built from a scenario's ``[name]`` table, whose keys are ``cls``'s fields.

    Raises:
        ConfigError: an unknown key (listing the known ones) or a missing one of ``needs``.
    """
    known = [f.name for f in fields(cls)]  # type: ignore[arg-type]
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise ConfigError(
            f"[{name}]: unknown key(s) {', '.join(unknown)}; known: {', '.join(known)}"
        )
    for key in needs:
        if key not in table:
            raise ConfigError(f"[{name}] needs {key}")
    return cls(**dict(table))


def to_table(effect: Any) -> dict[str, Any]:
    """The table that gives ``effect`` back: its fields, numbers as floats and vectors as
    lists, unset (None) ones left out."""
    out: dict[str, Any] = {}
    for f in fields(effect):
        value = getattr(effect, f.name)
        if value is None:
            continue
        out[f.name] = [float(v) for v in value] if isinstance(value, tuple) else float(value)
    return out
