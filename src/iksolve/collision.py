"""Signed distance between two collision shapes (`iksolve.shapes`), from Python.

A checked wrapper of the compiled `iksolve.kernels.distance.shape_distance`, which the
solver calls directly; the module docstring there says which method each pair uses.
"""

from __future__ import annotations

import numpy as np

from .errors import InputError
from .kernels.distance import shape_distance
from .kernels.layout import HALF_SPACE
from .shapes import Shape, as_shape


def signed_distance(a: Shape, b: Shape) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """The signed distance between shapes `a` and `b` (world coordinates) and its witnesses.

    Args:
        a: a shape.
        b: another shape; `a` and `b` are not both half-spaces.

    Returns:
        ``(distance, p_a, p_b, normal)``: `distance` [units] > 0 when apart, < 0 the
        penetration depth (the shortest translation that separates them); `p_a` (3,) on a's
        surface, `p_b` (3,) on b's; `normal` (3,) the unit vector from a toward b, so that
        ``distance == normal @ (p_b - p_a)`` and moving b along `normal` increases it.

    Raises:
        InputError: `a` or `b` is not a shape, or both are half-spaces (which overlap
            without bound unless exactly opposite).
    """
    a, b = as_shape(a, "a"), as_shape(b, "b")
    if a.kind == HALF_SPACE and b.kind == HALF_SPACE:
        raise InputError("the distance between two half-spaces is not defined "
                         "(they overlap without bound unless exactly opposite)")
    out = np.empty(10)
    shape_distance(a.kind, a.row, b.kind, b.row, out)
    return float(out[0]), out[1:4].copy(), out[4:7].copy(), out[7:10].copy()
