"""Joint types: how a joint's DOFs move its child frame relative to the joint's origin.

A joint's local motion is a product of elementary *primitives* (rotation about an axis,
translation along an axis, a quaternion rotation, or a custom transform), applied in
product order: ``M(q) = P_0(q) · P_1(q) · ...``. The model flattens these into arrays for
the compiled kernels, so every joint type but `Custom` runs at compiled speed.

Configuration coordinates ``q`` (``nq`` numbers) and tangent DOFs (``nv``) differ only for
quaternion joints (4 numbers, 3 DOFs); quaternions are stored (w, x, y, z) and their tangent
is the body-frame rotation vector: ``q_new = q * exp(dv)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .errors import ModelError

ROTATION, TRANSLATION, QUATERNION, CUSTOM = 0, 1, 2, 3
_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
_EULER_ORDERS = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx")


@dataclass(frozen=True)
class Primitive:
    """One elementary motion of a joint.

    Attributes:
        kind: ROTATION, TRANSLATION, QUATERNION or CUSTOM.
        axis: unit axis (3,) in the frame reached by the preceding primitives.
        coord: index of the first of the joint's own coordinates this primitive reads.
    """

    kind: int
    axis: tuple[float, float, float]
    coord: int


def _vector(value: Sequence[float] | float, size: int, what: str) -> np.ndarray:
    """A float vector of `size` from a scalar or sequence, or ModelError naming `what`."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(size, float(arr))
    if arr.shape != (size,):
        raise ModelError(f"{what} must have {size} values, got shape {arr.shape}")
    if np.isnan(arr).any():
        raise ModelError(f"{what} contains NaN")
    return arr


def _unit_axis(axis: Sequence[float], what: str = "axis") -> tuple[float, float, float]:
    """Normalise a 3-vector; ModelError if it is zero, not finite, or the wrong shape."""
    arr = _vector(axis, 3, what)
    norm = float(np.linalg.norm(arr))
    if not np.isfinite(norm) or norm < 1e-12:
        raise ModelError(f"{what} must be a finite non-zero 3-vector, got {arr.tolist()}")
    unit = arr / norm
    return (float(unit[0]), float(unit[1]), float(unit[2]))


class Joint:
    """Base class: a joint's coordinates, limits, rest values, stiffness and primitives.

    Attributes:
        nq: number of configuration coordinates.
        nv: number of tangent DOFs.
        lower, upper: (nq,) coordinate limits, -inf/inf where free.
        rest: (nq,) rest ("comfortable") coordinates.
        stiffness: (nv,) per-DOF stiffness; larger values make a DOF move less in solvers.
        name: base of the DOF names, or None to use the name of the frame the joint drives.
    """

    nq: int = 0
    nv: int = 0
    kind_name: str = "joint"
    is_rotational: tuple[bool, ...] = ()

    def __init__(
        self,
        lower: Sequence[float] | float = -np.inf,
        upper: Sequence[float] | float = np.inf,
        rest: Sequence[float] | float = 0.0,
        stiffness: Sequence[float] | float = 1.0,
        name: str | None = None,
    ):
        self.lower = _vector(lower, self.nq, f"{self.kind_name} lower limits")
        self.upper = _vector(upper, self.nq, f"{self.kind_name} upper limits")
        bad = np.nonzero(self.lower > self.upper)[0]
        if bad.size:
            i = int(bad[0])
            raise ModelError(
                f"{self.kind_name} limits have lower > upper for coordinate {i}: "
                f"{self.lower[i]} > {self.upper[i]}"
            )
        self.rest = _vector(rest, self.nq, f"{self.kind_name} rest values")
        if not np.isfinite(self.rest).all():
            raise ModelError(f"{self.kind_name} rest values must be finite")
        self.stiffness = _vector(stiffness, self.nv, f"{self.kind_name} stiffness")
        if not (np.isfinite(self.stiffness).all() and (self.stiffness > 0).all()):
            raise ModelError(f"{self.kind_name} stiffness must be finite and > 0")
        self.name = name

    def primitives(self) -> list[Primitive]:
        """The joint's motion as primitives, in product order."""
        return []

    def dof_suffixes(self) -> list[str]:
        """One suffix per tangent DOF, appended to the joint name as ``NAME.suffix``."""
        return []

    def __repr__(self) -> str:
        return f"{type(self).__name__}(nq={self.nq}, nv={self.nv})"


class Fixed(Joint):
    """A rigid connection: no DOFs."""

    kind_name = "fixed joint"

    def __init__(self) -> None:
        super().__init__()


class _AxisJoint(Joint):
    """A 1-DOF joint moving along or about one unit `axis` of the joint frame."""

    nq = nv = 1
    motion = ROTATION

    def __init__(
        self,
        axis: Sequence[float] = (0.0, 0.0, 1.0),
        lower: float = -np.inf,
        upper: float = np.inf,
        rest: float = 0.0,
        stiffness: float = 1.0,
        name: str | None = None,
    ):
        super().__init__(lower, upper, rest, stiffness, name)
        self.axis = _unit_axis(axis, f"{self.kind_name} axis")

    def primitives(self) -> list[Primitive]:
        """One rotation or translation primitive."""
        return [Primitive(self.motion, self.axis, 0)]

    def dof_suffixes(self) -> list[str]:
        """A single DOF, named as the joint itself."""
        return [""]


class Hinge(_AxisJoint):
    """A revolute joint: one rotation [rad] about a unit `axis` of the joint frame."""

    kind_name = "hinge"
    is_rotational = (True,)
    motion = ROTATION


class Prismatic(_AxisJoint):
    """A sliding joint: one translation [model units] along a unit `axis` of the joint frame."""

    kind_name = "prismatic joint"
    is_rotational = (False,)
    motion = TRANSLATION


class Ball(Joint):
    """A 3-DOF Euler-angle ball joint.

    Coordinates are the angles [rad] about the axes named by `order`, in that order. With
    ``intrinsic=False`` (the default, CSE169's convention) the first axis is applied first
    about fixed axes: ``order="xyz"`` gives ``R = Rz(q2) · Ry(q1) · Rx(q0)``. With
    ``intrinsic=True`` (BVH's convention) the product is written in the order given:
    ``order="zxy"`` gives ``R = Rz(q0) · Rx(q1) · Ry(q2)``.
    """

    nq = nv = 3
    kind_name = "ball joint"
    is_rotational = (True, True, True)

    def __init__(
        self,
        order: str = "xyz",
        lower: Sequence[float] | float = -np.inf,
        upper: Sequence[float] | float = np.inf,
        rest: Sequence[float] | float = 0.0,
        stiffness: Sequence[float] | float = 1.0,
        intrinsic: bool = False,
        name: str | None = None,
    ):
        order = order.lower()
        if order not in _EULER_ORDERS:
            raise ModelError(f"ball joint order must be one of {_EULER_ORDERS}, got {order!r}")
        super().__init__(lower, upper, rest, stiffness, name)
        self.order = order
        self.intrinsic = bool(intrinsic)

    def primitives(self) -> list[Primitive]:
        """Three rotations, in matrix-product order."""
        coords = [0, 1, 2] if self.intrinsic else [2, 1, 0]
        return [Primitive(ROTATION, _AXES[self.order[i]], i) for i in coords]

    def dof_suffixes(self) -> list[str]:
        """``x``, ``y``, ``z`` in coordinate order."""
        return list(self.order)


_CHANNELS = {
    "xposition": (TRANSLATION, "x"), "yposition": (TRANSLATION, "y"),
    "zposition": (TRANSLATION, "z"), "xrotation": (ROTATION, "x"),
    "yrotation": (ROTATION, "y"), "zrotation": (ROTATION, "z"),
}


class Channels(Joint):
    """A joint made of named channels, multiplied in the order given (BVH's convention).

    ``Channels(["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation",
    "Yrotation"])`` moves by ``T(x) T(y) T(z) Rz Rx Ry``; coordinates are in channel order,
    translations in model units and rotations in radians. DOFs are named ``NAME.<channel>``.
    """

    kind_name = "channel joint"

    def __init__(
        self,
        channels: Sequence[str],
        lower: Sequence[float] | float = -np.inf,
        upper: Sequence[float] | float = np.inf,
        rest: Sequence[float] | float = 0.0,
        stiffness: Sequence[float] | float = 1.0,
        name: str | None = None,
    ):
        names = list(channels)
        unknown = [c for c in names if str(c).lower() not in _CHANNELS]
        if unknown or not names:
            raise ModelError(f"channel joint: unknown channels {unknown}; known: "
                             f"{sorted({c.capitalize() for c in _CHANNELS})}")
        self.nq = self.nv = len(names)
        self.channels = tuple(names)
        self._motions = [_CHANNELS[c.lower()] for c in names]
        self.is_rotational = tuple(kind == ROTATION for kind, _ in self._motions)
        super().__init__(lower, upper, rest, stiffness, name)

    def primitives(self) -> list[Primitive]:
        """One primitive per channel, in the order given."""
        return [Primitive(kind, _AXES[axis], i) for i, (kind, axis) in enumerate(self._motions)]

    def dof_suffixes(self) -> list[str]:
        """The channel names as given (``Xposition``, ``Zrotation``, ...)."""
        return list(self.channels)


class Translation3(Joint):
    """Three translations [model units] along the joint frame's x, y and z axes."""

    nq = nv = 3
    kind_name = "translation joint"
    is_rotational = (False, False, False)

    def primitives(self) -> list[Primitive]:
        """Translations along x, y, z."""
        return [Primitive(TRANSLATION, _AXES[a], i) for i, a in enumerate("xyz")]

    def dof_suffixes(self) -> list[str]:
        """``x``, ``y``, ``z``."""
        return ["x", "y", "z"]


def _unit_quaternion(rest: Sequence[float], what: str) -> np.ndarray:
    quat = _vector(rest, 4, what)
    norm = float(np.linalg.norm(quat))
    if not np.isfinite(norm) or norm < 1e-12:
        raise ModelError(f"{what} must be a non-zero quaternion (w, x, y, z)")
    return quat / norm


class Spherical(Joint):
    """A 3-DOF rotation stored as a unit quaternion (w, x, y, z); no singularities, no limits."""

    nq, nv = 4, 3
    kind_name = "spherical joint"
    is_rotational = (True, True, True)

    def __init__(
        self,
        rest: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
        stiffness: Sequence[float] | float = 1.0,
        name: str | None = None,
    ):
        super().__init__(rest=_unit_quaternion(rest, "spherical rest"), stiffness=stiffness,
                         name=name)

    def primitives(self) -> list[Primitive]:
        """One quaternion primitive."""
        return [Primitive(QUATERNION, (0.0, 0.0, 0.0), 0)]

    def dof_suffixes(self) -> list[str]:
        """Body-frame rotation-vector components."""
        return ["rx", "ry", "rz"]


class Free(Joint):
    """A 6-DOF floating joint: translation (x, y, z) in the joint frame, then a quaternion.

    Coordinates: (x, y, z, w, qx, qy, qz); tangent: (dx, dy, dz) in the joint frame followed by
    a body-frame rotation vector.
    """

    nq, nv = 7, 6
    kind_name = "free joint"
    is_rotational = (False, False, False, True, True, True)

    def __init__(
        self,
        rest: Sequence[float] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
        lower: Sequence[float] | float = -np.inf,
        upper: Sequence[float] | float = np.inf,
        stiffness: Sequence[float] | float = 1.0,
        name: str | None = None,
    ):
        rest_arr = _vector(rest, 7, "free joint rest")
        rest_arr[3:] = _unit_quaternion(rest_arr[3:], "free joint rest rotation")
        lo = np.concatenate([_vector(lower, 3, "free joint lower limits"), np.full(4, -np.inf)])
        hi = np.concatenate([_vector(upper, 3, "free joint upper limits"), np.full(4, np.inf)])
        super().__init__(lo, hi, rest_arr, stiffness, name)

    def primitives(self) -> list[Primitive]:
        """Translations along x, y, z, then a quaternion."""
        moves = [Primitive(TRANSLATION, _AXES[a], i) for i, a in enumerate("xyz")]
        return moves + [Primitive(QUATERNION, (0.0, 0.0, 0.0), 3)]

    def dof_suffixes(self) -> list[str]:
        """``x y z`` then ``rx ry rz``."""
        return ["x", "y", "z", "rx", "ry", "rz"]


class Mimic(Joint):
    """A follower with no DOF of its own: it moves as ``multiplier * q_leader + offset``.

    `leader` names the frame driven by a 1-DOF joint (hinge or prismatic); `revolute`
    chooses rotation or translation about `axis`. Its motion adds to the leader's column.
    """

    kind_name = "mimic joint"

    def __init__(
        self,
        leader: str,
        axis: Sequence[float] = (0.0, 0.0, 1.0),
        multiplier: float = 1.0,
        offset: float = 0.0,
        revolute: bool = True,
    ):
        super().__init__()
        if not np.isfinite(multiplier) or not np.isfinite(offset):
            raise ModelError("mimic multiplier and offset must be finite")
        self.leader = leader
        self.axis = _unit_axis(axis, "mimic axis")
        self.multiplier = float(multiplier)
        self.offset = float(offset)
        self.revolute = bool(revolute)

    def primitives(self) -> list[Primitive]:
        """One rotation or translation reading the leader's coordinate."""
        return [Primitive(ROTATION if self.revolute else TRANSLATION, self.axis, 0)]


class Custom(Joint):
    """A joint whose local motion is any function of its coordinates: the slow path.

    `transform(q)` takes the joint's (nq,) coordinates and returns a 4x4 rigid transform;
    its Jacobian columns come from central differences with step `step`. Coordinates form a
    vector space (``q + dq``).
    """

    kind_name = "custom joint"

    def __init__(
        self,
        transform: Callable[[np.ndarray], np.ndarray],
        nq: int,
        lower: Sequence[float] | float = -np.inf,
        upper: Sequence[float] | float = np.inf,
        rest: Sequence[float] | float = 0.0,
        stiffness: Sequence[float] | float = 1.0,
        rotational: Sequence[bool] | bool = True,
        step: float = 1e-6,
        name: str | None = None,
    ):
        if not callable(transform):
            raise ModelError("custom joint transform must be callable")
        if int(nq) != nq or nq < 1:
            raise ModelError(f"custom joint nq must be a positive integer, got {nq!r}")
        if not (np.isfinite(step) and step > 0):
            raise ModelError(f"custom joint step must be > 0, got {step!r}")
        self.nq = self.nv = int(nq)
        super().__init__(lower, upper, rest, stiffness, name)
        self.transform = transform
        self.step = float(step)
        flags = np.broadcast_to(np.asarray(rotational, dtype=bool), (self.nq,))
        self.is_rotational = tuple(bool(f) for f in flags)
        self.evaluate(self.rest)

    def evaluate(self, q: np.ndarray) -> np.ndarray:
        """The local transform (4, 4) at coordinates `q` (nq,), checked to be rigid."""
        out = np.asarray(self.transform(np.array(q, dtype=float)), dtype=float)
        if out.shape != (4, 4) or not np.isfinite(out).all():
            raise ModelError(
                f"custom joint transform must return a finite 4x4 matrix, got shape {out.shape}"
            )
        rot = out[:3, :3]
        if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0:
            raise ModelError("custom joint transform must be rigid (orthonormal rotation)")
        return out

    def primitives(self) -> list[Primitive]:
        """One custom primitive covering all coordinates."""
        return [Primitive(CUSTOM, (0.0, 0.0, 0.0), 0)]

    def dof_suffixes(self) -> list[str]:
        """``q0``, ``q1``, ... (or the bare name for one coordinate)."""
        return [""] if self.nq == 1 else [f"q{i}" for i in range(self.nq)]
