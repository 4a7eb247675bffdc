"""The toolkit's own warnings of a block, kept to be said once instead of once per run spec.

``warnings.catch_warnings`` swaps the interpreter's warning state for every thread at once, so
a block that records warnings in one thread would also swallow those another thread raises
meanwhile. :func:`kept_warnings` therefore records only in the main thread; in another thread
(a study computed in the background beside others) it records nothing and lets every warning
through as it comes.
"""

from __future__ import annotations

import threading
import warnings
from collections.abc import Iterator
from contextlib import contextmanager

from aero_pin.exceptions import AeroPinWarning


@contextmanager
def kept_warnings() -> Iterator[list[warnings.WarningMessage]]:
    """The :class:`~aero_pin.exceptions.AeroPinWarning` s the block raises, in a list (empty
    outside the main thread, module docstring); other warnings are raised again as they
    were."""
    kept: list[warnings.WarningMessage] = []
    if threading.current_thread() is not threading.main_thread():
        yield kept
        return
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", AeroPinWarning)
        yield kept
    for w in caught:
        if issubclass(w.category, AeroPinWarning):
            kept.append(w)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
