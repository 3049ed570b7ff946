"""kernels.unmanaged: views without reference counting see and change the same memory."""

import numpy as np
import pytest
from numba import njit

from iksolve.kernels.unmanaged import unmanaged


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


def test_python_callers_are_told_it_is_compiled_only():
    with pytest.raises(NotImplementedError, match="compiled code only"):
        unmanaged(np.zeros(3))
