"""Borrowed arrays: views that carry no reference count, for the compiled generators.

numba counts references to every array it holds, with an atomic operation each time a view
is made or dropped, and a paused generator saves and reloads every array it keeps live: a
few such operations per live array per pause (docs/design.md 4.11). :func:`borrowed` gives
a generator views of its array arguments that share their data, shape and strides but no
reference count, so neither its pauses nor the views its kernels slice from them count
anything.

A borrowed view is valid while the array it was made from lives: a generator's own
arguments, which the generator holds until it is dropped, or a function's arguments, which
its caller holds for the call (the paper loop's ``member_block``). A borrowed view must never
outlive them: never yield, return or store one where a caller could keep it.
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def borrowed(typingctx, arrays):
    """``borrowed((a, b, ...))`` -> ``(a', b', ...)``: a view of each array (same type,
    data, shape and strides) with no reference count."""
    if not isinstance(arrays, types.BaseTuple) or not all(
        isinstance(a, types.Array) for a in arrays
    ):
        return None

    def codegen(context, builder, signature, args):
        views = []
        for array_type, value in zip(arrays, cgutils.unpack_tuple(builder, args[0]), strict=True):
            owner = context.make_array(array_type)(context, builder, value=value)
            view = context.make_array(array_type)(context, builder)
            for field in ("nitems", "itemsize", "data", "shape", "strides"):
                setattr(view, field, getattr(owner, field))
            view.meminfo = cgutils.get_null_value(view.meminfo.type)
            view.parent = cgutils.get_null_value(view.parent.type)
            views.append(view._getvalue())
        return context.make_tuple(builder, signature.return_type, views)

    return types.Tuple(tuple(arrays))(arrays), codegen
