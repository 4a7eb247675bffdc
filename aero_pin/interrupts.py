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


def interrupt_behind(exc: BaseException) -> Interrupted | None:
    """The :class:`Interrupted` behind ``exc`` (itself, or in its cause or context chain), if
    any: a handler that raised inside a Python callback of compiled code reaches the caller
    as a ``SystemError`` caused by it."""
    seen = set()
    link: BaseException | None = exc
    while link is not None and id(link) not in seen:
        if isinstance(link, Interrupted):
            return link
        seen.add(id(link))
        link = link.__cause__ or link.__context__
    return None


def is_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` is, or hides, an interrupt, or one was recorded meanwhile (a caller
    that records failures must re-raise these instead)."""
    return bool(_received) or interrupt_behind(exc) is not None
