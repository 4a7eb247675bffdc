"""Borrowed views (aero_pin.kernels.borrowed): the owner's data, shape and strides, no copy."""

from __future__ import annotations

import numpy as np
from numba import njit

from aero_pin.kernels.borrowed import borrowed


@njit
def _shape_strides_and_a_write(a, b):
    a2, b2 = borrowed((a, b))
    a2[1] = -1.0
    b2[1, 0, 1] = 7
    return a2.shape, a2.strides, b2.shape, b2.strides, a2.sum(), b2[:, 0, 1].sum()


@njit
def _paused_writes(a, n):
    (view,) = borrowed((a,))
    for k in range(n):
        view[k % view.shape[0]] += 1.0
        yield k


def test_a_borrowed_view_is_the_owners_memory_with_its_shape_and_strides():
    owner = np.arange(12.0).reshape(3, 4)[:, ::2][:, 1]  # non-contiguous 1-D, stride 32 B
    ints = np.arange(24).reshape(2, 3, 4)[:, ::2, 1:]  # non-contiguous 3-D integers
    expected_sum = owner.sum() - owner[1] - 1.0
    a_shape, a_strides, b_shape, b_strides, a_sum, b_sum = _shape_strides_and_a_write(owner, ints)
    assert (a_shape, a_strides) == (owner.shape, owner.strides)
    assert (b_shape, b_strides) == (ints.shape, ints.strides)
    assert owner[1] == -1.0 and ints[1, 0, 1] == 7  # written through the view
    assert a_sum == expected_sum and b_sum == ints[:, 0, 1].sum()


def test_a_generator_writes_through_its_borrowed_view_across_pauses():
    a = np.zeros(3)
    events = list(_paused_writes(a, 1000))
    assert events == list(range(1000))
    np.testing.assert_array_equal(a, [334.0, 333.0, 333.0])
