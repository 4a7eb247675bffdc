"""The command line's signal handler (aero_pin.cli._Signals): where it raises, where it waits."""

from __future__ import annotations

import os
import signal
import sys

import llvmlite
import numba
import pytest

from aero_pin import interrupts
from aero_pin.cli import _in_compiler, _Signals
from aero_pin.exceptions import Interrupted


def _frame_in(directory: str):
    """A live frame whose code is a file of ``directory`` (as numba's own functions are)."""
    namespace = {"sys": sys}
    exec(
        compile(
            "def here():\n    return sys._getframe()\n", os.path.join(directory, "x.py"), "exec"
        ),
        namespace,
    )
    return namespace["here"]()


@pytest.mark.parametrize("package", (numba, llvmlite))
def test_a_signal_inside_numba_or_llvmlite_is_recorded_not_raised(package):
    interrupts.clear()
    signals = _Signals()
    frame = _frame_in(os.path.dirname(package.__file__))
    assert _in_compiler(frame)
    signals.handler(signal.SIGTERM, frame)  # returns: raised at the next check instead
    with pytest.raises(Interrupted) as caught:
        interrupts.raise_if_received()
    assert caught.value.signum == signal.SIGTERM
    interrupts.clear()


def test_a_signal_anywhere_else_raises_at_once():
    interrupts.clear()
    frame = sys._getframe()
    assert not _in_compiler(frame)
    with pytest.raises(Interrupted) as caught:
        _Signals().handler(signal.SIGINT, frame)
    assert caught.value.signum == signal.SIGINT
    interrupts.clear()
