"""3-vectors as tuples of floats, compiled: no allocation, so hot geometric code stays flat.

Also the frame of a shape row (`iksolve.kernels.layout` SHAPE_FIELDS): its rotation's
columns are the local axes, and `to_local` / `to_world` move points and directions.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .layout import S_ORIGIN
from .layout import S_ROTATION as _R

Vec = tuple[float, float, float]


@njit(cache=True)
def add(a: Vec, b: Vec) -> Vec:
    """The sum a + b."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(cache=True)
def sub(a: Vec, b: Vec) -> Vec:
    """The difference a - b."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(cache=True)
def mul(s: float, a: Vec) -> Vec:
    """The multiple s a."""
    return (s * a[0], s * a[1], s * a[2])


@njit(cache=True)
def madd(a: Vec, s: float, b: Vec) -> Vec:
    """The sum a + s b."""
    return (a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2])


@njit(cache=True)
def dot(a: Vec, b: Vec) -> float:
    """The dot product a . b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def cross(a: Vec, b: Vec) -> Vec:
    """The cross product a x b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True)
def norm(a: Vec) -> float:
    """The length |a|."""
    return np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@njit(cache=True)
def perpendicular(a: Vec) -> Vec:
    """A unit vector perpendicular to `a` (any, if `a` is zero)."""
    ax, ay, az = abs(a[0]), abs(a[1]), abs(a[2])
    if ax <= ay and ax <= az:
        p = (0.0, a[2], -a[1])
    elif ay <= az:
        p = (-a[2], 0.0, a[0])
    else:
        p = (a[1], -a[0], 0.0)
    size = norm(p)
    return mul(1.0 / size, p) if size > 0.0 else (1.0, 0.0, 0.0)


@njit(cache=True)
def sign(x: float) -> float:
    """+1 for x >= 0, else -1."""
    return 1.0 if x >= 0.0 else -1.0


@njit(cache=True)
def clamp(x: float, lo: float, hi: float) -> float:
    """The number x limited to [lo, hi]."""
    return lo if x < lo else (hi if x > hi else x)


@njit(cache=True)
def axis(row: np.ndarray, k: int) -> Vec:
    """The local axis k (column k of the rotation) of a shape row, in world coordinates."""
    return (row[_R + k], row[_R + 3 + k], row[_R + 6 + k])


@njit(cache=True)
def origin(row: np.ndarray) -> Vec:
    """The origin of a shape row."""
    return (row[S_ORIGIN], row[S_ORIGIN + 1], row[S_ORIGIN + 2])


@njit(cache=True)
def dir_to_local(row: np.ndarray, v: Vec) -> Vec:
    """The world direction `v` in the row's local coordinates: R^T v."""
    return (row[_R] * v[0] + row[_R + 3] * v[1] + row[_R + 6] * v[2],
            row[_R + 1] * v[0] + row[_R + 4] * v[1] + row[_R + 7] * v[2],
            row[_R + 2] * v[0] + row[_R + 5] * v[1] + row[_R + 8] * v[2])


@njit(cache=True)
def dir_to_world(row: np.ndarray, v: Vec) -> Vec:
    """The local direction `v` in world coordinates: R v."""
    return (row[_R] * v[0] + row[_R + 1] * v[1] + row[_R + 2] * v[2],
            row[_R + 3] * v[0] + row[_R + 4] * v[1] + row[_R + 5] * v[2],
            row[_R + 6] * v[0] + row[_R + 7] * v[1] + row[_R + 8] * v[2])


@njit(cache=True)
def to_local(row: np.ndarray, p: Vec) -> Vec:
    """The world point `p` in the row's local coordinates: R^T (p - origin)."""
    return dir_to_local(row, sub(p, origin(row)))


@njit(cache=True)
def to_world(row: np.ndarray, p: Vec) -> Vec:
    """The local point `p` in world coordinates: origin + R p."""
    return add(origin(row), dir_to_world(row, p))
