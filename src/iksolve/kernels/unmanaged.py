"""Unmanaged views: arrays that compiled helpers can take without reference counting.

Numba counts references to every array a helper binds, with atomic updates (several ns
each). The solve loop binds about fifty arrays per iteration (counted with gdb); on unmanaged
views dls on the 7-DOF arm takes 1.68 instead of 2.06 us per iteration
(`benchmarks/bench_iteration.py`). A view made by `unmanaged` carries no memory-manager record,
so those updates become a null check. The caller must keep the viewed array alive while the
view is used (in practice: a function argument, or a buffer its caller allocated).
"""

from __future__ import annotations

import numpy as np
from numba import carray, types
from numba.extending import intrinsic, overload


@intrinsic
def _data_pointer(typingctx, arr):  # type: ignore[no-untyped-def]
    """Pointer to the first element of a C-contiguous array."""
    sig = types.CPointer(arr.dtype)(arr)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        return context.make_array(signature.args[0])(context, builder, args[0]).data

    return sig, codegen


def unmanaged(arr: np.ndarray) -> np.ndarray:
    """The same memory, shape and dtype as `arr`, without reference counting (compiled only).

    A writable C-contiguous array gets an unmanaged view; any other array is returned as it
    is (still correct, only slower).
    """
    raise NotImplementedError("unmanaged is for compiled code only")


@overload(unmanaged)
def _unmanaged_impl(arr):  # type: ignore[no-untyped-def]
    if isinstance(arr, types.Array) and arr.layout == "C" and arr.mutable:
        def view(arr):  # type: ignore[no-untyped-def]
            return carray(_data_pointer(arr), arr.shape)
        return view

    def same(arr):  # type: ignore[no-untyped-def]
        return arr
    return same


def view_of(buffer: np.ndarray, at: int, shape: tuple[int, ...]) -> np.ndarray:
    """An unmanaged C-ordered view of ``buffer[at:]`` (1-D, C-contiguous) with `shape`.

    Like ``buffer[at:at + size].reshape(shape)``, without reference counting and without
    Numba's reshape helper (a call per view). Compiled code only; `buffer` must hold the
    elements and outlive the view.
    """
    raise NotImplementedError("view_of is for compiled code only")


@overload(view_of)
def _view_of_impl(buffer, at, shape):  # type: ignore[no-untyped-def]
    def carve(buffer, at, shape):  # type: ignore[no-untyped-def]
        return carray(_data_pointer(buffer[at:]), shape)
    return carve
