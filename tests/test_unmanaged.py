"""kernels.unmanaged: views without reference counting see and change the same memory."""

import numpy as np
import pytest
from numba import njit

from iksolve.kernels.unmanaged import unmanaged, view_of


@njit
def _double_through_view(arr):
    view = unmanaged(arr)
    for i in range(view.shape[0]):
        for j in range(view.shape[1]):
            view[i, j] *= 2.0
    return view.sum()


def test_view_writes_reach_the_array():
    arr = np.arange(12.0).reshape(3, 4)
    total = _double_through_view(arr)
    np.testing.assert_array_equal(arr, 2.0 * np.arange(12.0).reshape(3, 4))
    assert total == 2.0 * np.arange(12.0).sum()


def test_strided_arrays_pass_through_unchanged():
    base = np.arange(24.0).reshape(6, 4)
    strided = base[::2]  # not C-contiguous: no unmanaged view, the array itself
    _double_through_view(strided)
    expected = np.arange(24.0).reshape(6, 4)
    expected[::2] *= 2.0
    np.testing.assert_array_equal(base, expected)


@njit
def _carve(buffer, rows):
    block = view_of(buffer, 2, (rows, 3))
    empty = view_of(buffer, buffer.shape[0], (0, 4, 4))
    block[rows - 1, 2] = -1.0
    return block.copy(), empty.shape


def test_view_of_is_the_reshaped_slice():
    buffer = np.arange(20.0)
    block, empty_shape = _carve(buffer, 4)
    expected = np.arange(20.0)[2:14].reshape(4, 3)
    expected[3, 2] = -1.0
    np.testing.assert_array_equal(block, expected)
    assert buffer[13] == -1.0  # written through the view
    assert empty_shape == (0, 4, 4)


def test_python_callers_are_told_it_is_compiled_only():
    with pytest.raises(NotImplementedError, match="compiled code only"):
        unmanaged(np.zeros(3))
    with pytest.raises(NotImplementedError, match="compiled code only"):
        view_of(np.zeros(3), 0, (3,))
