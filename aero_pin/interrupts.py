"""The last interrupting signal the command line received, for long loops to act on.

The command line's SIGINT / SIGTERM handler raises :class:`~aero_pin.exceptions.Interrupted`
wherever Python happens to be. When that is a Python callback of compiled code (numba
fetching a constant, a C extension calling back), the compiled caller may drop the
exception, and the run would go on. The handler therefore also records the signal here,
and the simulation loops call :func:`raise_if_received` at their periodic checks.
"""

from __future__ import annotations

from aero_pin.exceptions import Interrupted

_received: list[int] = []


def note(signum: int) -> None:
    """Record that ``signum`` interrupted the process."""
    _received[:] = [signum]


def clear() -> None:
    """Forget any recorded signal (a command starts)."""
    _received.clear()


def raise_if_received() -> None:
    """Raise :class:`Interrupted` if a signal was recorded.

    Raises:
        Interrupted: with the recorded signal number.
    """
    if _received:
        raise Interrupted(_received[0])
