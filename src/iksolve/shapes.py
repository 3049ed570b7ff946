"""Collision shapes: spheres, capsules, boxes, cylinders and half-spaces, as immutable values.

Each shape is a convex core placed by a rigid pose, swollen by a radius: a sphere is a point
and its radius, a capsule a segment along its local z axis, a box its half extents, a
cylinder a disc swept along local z, a half-space the side of its local xy plane that its
local z axis points away from (the free side is ``n . x >= offset``). The compiled kernels
see a shape as one row of `iksolve.kernels.layout.SHAPE_FIELDS` and its kind; `placed`
moves a shape by a transform (a frame's shapes are given in the frame's coordinates).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np

from .errors import InputError
from .kernels.layout import (
    BOX,
    CAPSULE,
    CYLINDER,
    HALF_SPACE,
    S_HALF,
    S_ORIGIN,
    S_RADIUS,
    S_ROTATION,
    SHAPE_FLOATS,
    SPHERE,
)

_RIGID_TOL = 1e-6


def _vector(value: Sequence[float] | np.ndarray, what: str) -> np.ndarray:
    """A finite float 3-vector; InputError naming `what` otherwise."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be 3 numbers, got {value!r}") from None
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise InputError(f"{what} must be a finite 3-vector, got {value!r}")
    return arr


def checked_length(value: object, what: str, allow_zero: bool = False) -> float:
    """A finite number > 0 (>= 0 with `allow_zero`); InputError naming `what` otherwise."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(number) or number < 0.0 or (number == 0.0 and not allow_zero):
        raise InputError(f"{what} must be finite and {'>= 0' if allow_zero else '> 0'}, "
                         f"got {value!r}")
    return number


def _pose(value: Sequence[Sequence[float]] | np.ndarray, what: str) -> np.ndarray:
    """A rigid 4x4 transform (a copy); InputError naming `what` otherwise."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a 4x4 transform, got {value!r}") from None
    if arr.shape != (4, 4) or not np.isfinite(arr).all():
        raise InputError(f"{what} must be a finite 4x4 transform, got shape {arr.shape}")
    rotation = arr[:3, :3]
    if (np.abs(rotation @ rotation.T - np.eye(3)).max() > _RIGID_TOL
            or np.linalg.det(rotation) < 0.0):
        raise InputError(f"{what}'s 3x3 block is not a rotation matrix (orthonormal, det +1)")
    if np.abs(arr[3] - (0.0, 0.0, 0.0, 1.0)).max() > _RIGID_TOL:
        raise InputError(f"{what}'s last row must be (0, 0, 0, 1) (is it transposed?)")
    return arr


def _frame_along(axis: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) whose third column is the unit vector `axis`."""
    helper = np.zeros(3)
    helper[int(np.argmin(np.abs(axis)))] = 1.0
    x = np.cross(helper, axis)
    x /= np.linalg.norm(x)
    return np.column_stack((x, np.cross(axis, x), axis))


class Shape:
    """A convex collision shape: `kind`, its encoded `row` (SHAPE_FLOATS,), read-only."""

    kind: int
    row: np.ndarray

    def _set(self, rotation: np.ndarray, origin: np.ndarray, half: Sequence[float],
             radius: float) -> None:
        row = np.zeros(SHAPE_FLOATS)
        row[S_ROTATION:S_ROTATION + 9] = rotation.reshape(9)
        row[S_ORIGIN:S_ORIGIN + 3] = origin
        row[S_HALF:S_HALF + 3] = half
        row[S_RADIUS] = radius
        row.flags.writeable = False
        object.__setattr__(self, "row", row)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable: make a new one")

    def __getstate__(self) -> dict[str, object]:
        return {"row": self.row}

    def __setstate__(self, state: dict[str, np.ndarray]) -> None:
        row = np.array(state["row"], dtype=float)
        row.flags.writeable = False  # unpickled arrays are writeable
        object.__setattr__(self, "row", row)

    @property
    def pose(self) -> np.ndarray:
        """(4, 4) the core's placement: rotation and origin."""
        out = np.eye(4)
        out[:3, :3] = self.row[S_ROTATION:S_ROTATION + 9].reshape(3, 3)
        out[:3, 3] = self.row[S_ORIGIN:S_ORIGIN + 3]
        return out

    def placed(self, transform: np.ndarray) -> Shape:
        """The same shape moved by the rigid `transform` (4, 4): ``transform @ pose``."""
        moved = _pose(transform, "transform") @ self.pose
        copy = object.__new__(type(self))
        copy._set(moved[:3, :3], moved[:3, 3], self.row[S_HALF:S_HALF + 3],
                  float(self.row[S_RADIUS]))
        return copy

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and bool(np.array_equal(self.row, other.row))

    def __hash__(self) -> int:
        return hash((type(self).__name__, self.row.tobytes()))


class Sphere(Shape):
    """A ball of `radius` [units] about `center` (3,)."""

    kind = SPHERE

    def __init__(self, center: Sequence[float] | np.ndarray, radius: float):
        self._set(np.eye(3), _vector(center, "center"), (0.0, 0.0, 0.0),
                  checked_length(radius, "radius"))

    @property
    def center(self) -> np.ndarray:
        """(3,) the center."""
        return self.row[S_ORIGIN:S_ORIGIN + 3].copy()

    @property
    def radius(self) -> float:
        """The radius [units]."""
        return float(self.row[S_RADIUS])

    def __repr__(self) -> str:
        return f"Sphere(center={self.center.tolist()}, radius={self.radius:g})"


class Capsule(Shape):
    """The points within `radius` [units] of the segment from `p0` to `p1` (3,) each.

    ``p0 == p1`` is a sphere.
    """

    kind = CAPSULE

    def __init__(self, p0: Sequence[float] | np.ndarray, p1: Sequence[float] | np.ndarray,
                 radius: float):
        a, b = _vector(p0, "p0"), _vector(p1, "p1")
        axis = b - a
        length = float(np.linalg.norm(axis))
        rotation = _frame_along(axis / length) if length > 0.0 else np.eye(3)
        self._set(rotation, 0.5 * (a + b), (0.0, 0.0, 0.5 * length),
                  checked_length(radius, "radius"))

    @property
    def p0(self) -> np.ndarray:
        """(3,) one end of the segment."""
        return self._end(-1.0)

    @property
    def p1(self) -> np.ndarray:
        """(3,) the other end."""
        return self._end(1.0)

    def _end(self, sign: float) -> np.ndarray:
        axis = self.row[S_ROTATION:S_ROTATION + 9].reshape(3, 3)[:, 2]
        return self.row[S_ORIGIN:S_ORIGIN + 3] + sign * self.row[S_HALF + 2] * axis

    @property
    def radius(self) -> float:
        """The radius [units]."""
        return float(self.row[S_RADIUS])

    def __repr__(self) -> str:
        return f"Capsule(p0={self.p0.tolist()}, p1={self.p1.tolist()}, radius={self.radius:g})"


class Box(Shape):
    """A box centred at `pose` (4, 4)'s origin, its edges along `pose`'s axes.

    Args:
        pose: rigid transform of the box's center.
        half_extents: (3,) half the edge lengths along the box's x, y, z [units], > 0.
    """

    kind = BOX

    def __init__(self, pose: Sequence[Sequence[float]] | np.ndarray,
                 half_extents: Sequence[float] | np.ndarray):
        transform = _pose(pose, "pose")
        half = _vector(half_extents, "half_extents")
        if (half <= 0.0).any():
            raise InputError(f"half_extents must be > 0, got {half.tolist()}")
        self._set(transform[:3, :3], transform[:3, 3], half, 0.0)

    @property
    def half_extents(self) -> np.ndarray:
        """(3,) half edge lengths [units]."""
        return self.row[S_HALF:S_HALF + 3].copy()

    def __repr__(self) -> str:
        return f"Box(center={self.pose[:3, 3].tolist()}, half_extents={self.half_extents.tolist()})"


class Cylinder(Shape):
    """A solid cylinder of `radius` and `length` [units] along `pose`'s z axis, centred there.

    (URDF's ``<cylinder>``.)
    """

    kind = CYLINDER

    def __init__(self, pose: Sequence[Sequence[float]] | np.ndarray, radius: float,
                 length: float):
        transform = _pose(pose, "pose")
        self._set(transform[:3, :3], transform[:3, 3],
                  (checked_length(radius, "radius"), 0.0,
                   0.5 * checked_length(length, "length")), 0.0)

    @property
    def radius(self) -> float:
        """The radius [units]."""
        return float(self.row[S_HALF])

    @property
    def length(self) -> float:
        """The length along its axis [units]."""
        return 2.0 * float(self.row[S_HALF + 2])

    def __repr__(self) -> str:
        return (f"Cylinder(center={self.pose[:3, 3].tolist()}, radius={self.radius:g}, "
                f"length={self.length:g})")


class HalfSpace(Shape):
    """The solid side ``n . x <= offset`` of a plane; free where ``n . x >= offset``.

    A floor at z = 0 is ``HalfSpace((0, 0, 1), 0.0)``.

    Args:
        normal: (3,) the plane's normal, pointing into free space (normalised here).
        offset: the plane's signed distance from the origin along `normal` [units].
    """

    kind = HALF_SPACE

    def __init__(self, normal: Sequence[float] | np.ndarray, offset: float = 0.0):
        n = _vector(normal, "normal")
        size = float(np.linalg.norm(n))
        if size < 1e-12:
            raise InputError(f"normal must not be zero, got {n.tolist()}")
        try:
            d = float(offset)
        except (TypeError, ValueError):
            raise InputError(f"offset must be a number, got {offset!r}") from None
        if not math.isfinite(d):
            raise InputError(f"offset must be finite, got {offset!r}")
        n = n / size
        self._set(_frame_along(n), d * n, (0.0, 0.0, 0.0), 0.0)

    @property
    def normal(self) -> np.ndarray:
        """(3,) the unit normal, into free space."""
        return self.row[S_ROTATION:S_ROTATION + 9].reshape(3, 3)[:, 2].copy()

    @property
    def offset(self) -> float:
        """The plane's distance from the origin along `normal` [units]."""
        return float(self.normal @ self.row[S_ORIGIN:S_ORIGIN + 3])

    def __repr__(self) -> str:
        return f"HalfSpace(normal={self.normal.tolist()}, offset={self.offset:g})"


SHAPE_TYPES = (Sphere, Capsule, Box, Cylinder, HalfSpace)


class DeferredShapes(ABC):
    """Shapes made only when they are asked for (a URDF link's meshes: read, then fitted).

    A model holds these beside its shapes; ``Model.collision_shapes`` calls `resolve`.
    """

    @abstractmethod
    def resolve(self) -> tuple[Shape, ...]:
        """The shapes, in their frame's coordinates.

        Raises:
            FormatError: a file they are made from is missing, unreadable or malformed.
        """


def as_shape(value: object, what: str) -> Shape:
    """`value` if it is a Shape; InputError naming `what` otherwise."""
    if not isinstance(value, Shape):
        raise InputError(f"{what} must be an iksolve shape "
                         f"({', '.join(t.__name__ for t in SHAPE_TYPES)}), got {value!r}")
    return value


def encode_shapes(shapes: Sequence[Shape]) -> tuple[np.ndarray, np.ndarray]:
    """The kernels' ``(kinds (k,) int64, rows (k, SHAPE_FLOATS))`` of `shapes`."""
    kinds = np.array([s.kind for s in shapes], dtype=np.int64)
    rows = np.array([s.row for s in shapes], dtype=float).reshape(len(shapes), SHAPE_FLOATS)
    return kinds, rows
