"""How a part says whether it runs compiled: :func:`overrides`.

Each part kind (plant, control law, channel controller, observer, feed-forward) answers for
itself whether the compiled loops can run it (``runs_compiled``, ``kernel_form``,
``adds_nothing``, ...). A built-in part's compiled form implements the methods of the class
that declares it; a subclass that replaces one of those methods no longer matches its
compiled form, so it runs through its own Python methods. :func:`overrides` is that test.
"""

from __future__ import annotations


def overrides(part: object, base: type, methods: tuple[str, ...]) -> bool:
    """Whether ``part``'s class replaces any of ``base``'s ``methods`` (by name)."""
    cls = type(part)
    return any(getattr(cls, name) is not getattr(base, name) for name in methods)
