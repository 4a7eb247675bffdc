"""Checks of the arrays the API is given: real numbers, the right shape, finite, unit
quaternions, and a robot where a robot is needed.

Each raises the package's own exception (subclassing the builtin that fits) with a message
naming the argument, what it was and what is allowed.
"""

from __future__ import annotations

import math

import numpy as np

from aero_pin.exceptions import DimensionError, InputTypeError, NonFiniteError, QuaternionError

QUATERNION_TOLERANCE = 1e-6
"""A quaternion is taken as a rotation when | ||q|| - 1 | <= this; beyond it, it is refused
(it is never normalised silently: (10, 0, 0, 10) is not a rotation)."""


def real_array(name: str, value: object) -> np.ndarray:
    """``value`` as a float array; refuses strings, booleans, complex numbers and None.

    Raises:
        InputTypeError: not an array of real numbers.
    """
    if value is None or isinstance(value, str | bytes):
        raise InputTypeError(
            f"{name} = {value!r} ({type(value).__name__}); need an array of real numbers"
        )
    try:
        arr = np.asarray(value)
    except ValueError:  # ragged nesting
        arr = np.asarray(value, dtype=object)
    kind = arr.dtype.kind
    if kind == "f":
        return arr if arr.dtype == np.float64 else arr.astype(np.float64)
    if kind in "iu":
        return arr.astype(np.float64)
    if kind == "b":
        raise InputTypeError(f"{name} is an array of booleans; need real numbers")
    if kind == "O" and not any(isinstance(v, bool | np.bool_ | str) for v in arr.ravel()):
        try:
            return arr.astype(np.float64)
        except (TypeError, ValueError):
            pass
    shown = repr(value)
    shown = shown if len(shown) <= 60 else shown[:57] + "..."
    raise InputTypeError(f"{name} = {shown} (dtype {arr.dtype}); need real numbers")


def real_vector(name: str, value: object, size: int, finite: bool = True) -> np.ndarray:
    """``value`` as a (size,) float array, finite unless ``finite=False``.

    Raises:
        InputTypeError: not real numbers.
        DimensionError: another shape.
        NonFiniteError: NaN or inf in it.
    """
    arr = real_array(name, value)
    if arr.shape != (size,):
        raise DimensionError(f"{name} has shape {arr.shape}; it must be ({size},)")
    if finite and not np.isfinite(arr).all():
        bad = int(np.argmin(np.isfinite(arr)))
        raise NonFiniteError(
            f"{name}[{bad}] = {float(arr[bad])!r}; every entry must be a finite number"
        )
    return arr


def batch_arrays(owner: str, n: int, named: dict[str, object]) -> list[np.ndarray]:
    """The values of ``named`` as float64, after checking each is ``(n, 6)`` (a batch of
    ``n`` members, six channels), or ``(6,)`` for the input gains ``g``.

    The compiled kernels index rows without bounds checks, so their callers check here.

    Raises:
        DimensionError: naming the argument, its shape, the ``owner`` and the shape needed.
    """
    out = []
    for name, value in named.items():
        array = np.asarray(value, dtype=float)
        need = (6,) if name == "g" else (n, 6)
        if array.shape != need:
            raise DimensionError(
                f"{name} has shape {array.shape}; the {owner}'s state is for a batch of {n}, "
                f"so it must be {need}"
            )
        out.append(array)
    return out


def require_unit_quaternion(name: str, quat: np.ndarray) -> np.ndarray:
    """``quat`` (4,), unchanged, if its norm is 1 within :data:`QUATERNION_TOLERANCE`.

    Raises:
        QuaternionError: otherwise (the zero quaternion included).
    """
    norm = math.sqrt(float(quat @ quat))
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        raise QuaternionError(
            f"{name} = {tuple(float(x) for x in quat)} has norm {norm:.9g}; a rotation needs a "
            f"unit quaternion (| |q| - 1 | <= {QUATERNION_TOLERANCE:g}); normalise it first"
        )
    return quat
