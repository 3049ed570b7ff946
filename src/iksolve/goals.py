"""Goals for end effectors: what a solve should reach, each with a weight and a point offset.

Every goal contributes residual rows ``e = g - f(q)`` and Jacobian rows ``df/dq`` to one
stacked system. Rows are multiplied by the goal's weight. Orientation errors are rotation
vectors: world-frame ``log(R_target · R^T)``, the same rotation as ``log(E^-1 G)`` expressed
in the world.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .errors import InputError
from .kernels import goals as kernel_goals
from .kernels.layout import (
    AIM,
    DISTANCE,
    G_ROTATION,
    G_TARGET,
    GOAL_FLOATS,
    KIND_ROWS,
    ORIENTATION,
    POSE,
    POSITION,
)
from .model import Model

_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False
_EYE9 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
_NONE3 = [0.0, 0.0, 0.0]
_NOT_ROTATION = "{} is not a rotation matrix (orthonormal, det +1)"
_POSE_PROBLEMS = {kernel_goals.POSE_NOT_FINITE: "target contains NaN or inf",
                  kernel_goals.POSE_NOT_ROTATION: _NOT_ROTATION.format("target's 3x3 block"),
                  kernel_goals.POSE_NOT_RIGID: "target's last row must be (0, 0, 0, 1) (is it "
                                               "transposed?)"}


def _array(value: Sequence[float] | np.ndarray, shape: tuple[int, ...],
           what: str) -> np.ndarray:
    """A float copy of `value` with `shape`; InputError naming `what` otherwise."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be numbers of shape {shape}, got {value!r}") from None
    if arr.shape != shape:
        raise InputError(f"{what} must have shape {shape}, got {arr.shape}")
    return arr


def _finite(value: Sequence[float] | np.ndarray, shape: tuple[int, ...],
            what: str) -> tuple[np.ndarray, list[float]]:
    """A finite float array of `shape` (a read-only copy) and its entries as a flat list.

    Raises InputError naming `what` otherwise.
    """
    arr = _array(value, shape, what)
    flat = arr.ravel().tolist()
    # (at this size Python beats numpy's reductions; a finite sum means finite entries, and
    # only an overflowing or non-finite sum needs the entry-by-entry look)
    if not math.isfinite(sum(flat)) and not all(map(math.isfinite, flat)):
        raise InputError(f"{what} contains NaN or inf")
    arr.setflags(write=False)
    return arr, flat


def _positive_weight(weight: float) -> float:
    try:
        value = float(weight)
    except (TypeError, ValueError):
        raise InputError(f"weight must be a number, got {weight!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"weight must be finite and > 0, got {weight!r}")
    return value


def _check_rotation(rows: list[float], what: str) -> None:
    """InputError unless the 9 numbers (row-major 3x3) are orthonormal (1e-6) with det +1."""
    a, b, c, d, e, f, g, h, i = rows
    defect = max(abs(a * a + b * b + c * c - 1.0), abs(d * d + e * e + f * f - 1.0),
                 abs(g * g + h * h + i * i - 1.0), abs(a * d + b * e + c * f),
                 abs(a * g + b * h + c * i), abs(d * g + e * h + f * i))
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if defect > 1e-6 or det < 0:
        raise InputError(_NOT_ROTATION.format(what))


class Goal:
    """Base of all goals: an effector frame, a weight, and an optional local point.

    Goals are values: their attributes cannot change after construction (make a new goal to
    move one), so each goal is checked and encoded for the kernels once, when it is made.

    Args:
        effector: frame name.
        weight: multiplies the goal's residual rows (> 0).
        point: (3,) point in the effector's frame the goal is about (default its origin).
    """

    kind: int = POSITION
    other: str | None = None

    def __init__(self, effector: str, weight: float = 1.0,
                 point: Sequence[float] | None = None):
        self._store(effector, weight, point, _NONE3, _EYE9)

    def _store(self, effector: str, weight: float, point: Sequence[float] | None,
               goal_point: list[float], rotation: list[float], goal_axis: list[float] = _NONE3,
               goal_distance: float = 0.0, **attributes: object) -> None:
        """Check the common fields, set every attribute and the encoded float row, once.

        The row (1, GOAL_FLOATS) holds the fields of `iksolve.kernels.layout.GOAL_FIELDS` in
        their order (written out here: `layout.pack` costs microseconds per goal); the
        tolerance -1: none of its own.
        """
        weight, point_arr, point_list = self._common(effector, weight, point)
        rows = np.array([[*point_list, *goal_point, *rotation, *goal_axis, weight,
                          goal_distance, -1.0]])  # never written
        self.__dict__.update(effector=effector, weight=weight, point=point_arr, **attributes,
                             _rows=rows, _encoded=None)

    @staticmethod
    def _common(effector: str, weight: float, point: Sequence[float] | None
                ) -> tuple[float, np.ndarray, list[float]]:
        """The checked weight, and the local point (3,) read-only and as a list.

        Raises InputError for a bad effector, weight or point.
        """
        if type(effector) is not str and not isinstance(effector, int):
            raise InputError(f"effector must be a frame name, got {effector!r}")
        point_arr, point_list = (_ZERO3, _NONE3) if point is None else _finite(point, (3,),
                                                                                 "point")
        return _positive_weight(weight), point_arr, point_list

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"{type(self).__name__} goals are immutable; make a new one "
                             f"instead of setting {name!r}")

    def encode(self, model: Model) -> tuple[tuple[int, int, int], np.ndarray]:
        """Integer row (kind, frame, other frame) and float rows (1, GOAL_FLOATS) for the kernels.

        The float rows are the goal's own: read them, never write into them.
        """
        other = -1 if self.other is None else model.frame_index(self.other, "other")
        return (self.kind, model.frame_index(self.effector), other), self._rows

    def kernel_arrays(self, model: Model) -> tuple[np.ndarray, np.ndarray]:
        """This goal alone as kernel arrays (1, 3) and (1, GOAL_FLOATS), without copies.

        Both are shared (the integer row by every goal of its kind and frames on `model`):
        read them, never write into them. The goal remembers them for the last model used.
        """
        encoded = self._encoded
        if encoded is not None and encoded[0] is model:
            return encoded[1], self._rows
        # by frame names: a new goal on known frames skips the name-to-index lookups
        names = (self.kind, self.effector, self.other)
        named = type(self.effector) is str and (self.other is None or type(self.other) is str)
        ints = model._goal_ints.get(names) if named else None
        if ints is None:
            key, _ = self.encode(model)
            ints = model._goal_ints.get(key)
            if ints is None:
                ints = model._goal_ints[key] = np.array([key], dtype=np.int64)
            if named:
                model._goal_ints[names] = ints
        self.__dict__["_encoded"] = (model, ints)  # (a cache, not a visible attribute)
        return ints, self._rows

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.effector!r}, weight={self.weight})"


class Position(Goal):
    """Move a point of the effector to a world `target` (3,) [model units]."""

    kind = POSITION

    def __init__(self, effector: str, target: Sequence[float], weight: float = 1.0,
                 point: Sequence[float] | None = None):
        target_arr, target_list = _finite(target, (3,), "target")
        self._store(effector, weight, point, target_list, _EYE9, target=target_arr)


class Orientation(Goal):
    """Turn the effector to a world rotation `target` (3x3, or the rotation of a 4x4)."""

    kind = ORIENTATION

    def __init__(self, effector: str, target: np.ndarray, weight: float = 1.0):
        arr = np.asarray(target)
        rot, rows = _finite(arr[:3, :3] if arr.shape == (4, 4) else arr, (3, 3), "target")
        _check_rotation(rows, "target")
        self._store(effector, weight, None, _NONE3, rows, target=rot)


class Pose(Goal):
    """Reach a full world pose `target` (4x4, a rigid transform: last row (0, 0, 0, 1)).

    The goal is the target's position for the point and its rotation for the effector.
    """

    kind = POSE

    def __init__(self, effector: str, target: np.ndarray, weight: float = 1.0,
                 point: Sequence[float] | None = None):
        matrix = _array(target, (4, 4), "target")  # (a copy: the row is made from it)
        if type(effector) is str and type(weight) is float and 0.0 < weight < math.inf and (
                point is None):  # the usual goal, checked here: `_common` costs 0.3 us more
            point_arr = _ZERO3
        else:
            weight, point_arr, _ = self._common(effector, weight, point)
        rows = np.empty((1, GOAL_FLOATS))  # never written after this
        problem = kernel_goals.pose_row(matrix, point_arr, weight, rows)  # checks, compiled
        if problem:
            raise InputError(_POSE_PROBLEMS[problem])
        self.__dict__.update(effector=effector, weight=weight, point=point_arr, _rows=rows,
                             _encoded=None)

    @property
    def target(self) -> np.ndarray:
        """(4, 4) the target, read-only: made from the goal's row when first read.

        (Marking an array read-only costs 0.6 us, 8 us after other code has run, and a solve
        never reads this.) The last row is (0, 0, 0, 1), as checked to 1e-6.
        """
        target = self.__dict__.get("_target")
        if target is None:
            row = self._rows[0]
            target = np.eye(4)
            target[:3, :3] = row[G_ROTATION:G_ROTATION + 9].reshape(3, 3)
            target[:3, 3] = row[G_TARGET:G_TARGET + 3]
            target.flags.writeable = False
            self.__dict__["_target"] = target
        return target


class Aim(Goal):
    """Point the effector's local `axis` (3,) at a world `point` (3,) (a look-at goal).

    `origin` (3,) is where the axis starts, in the effector frame (default its origin).
    """

    kind = AIM

    def __init__(self, effector: str, axis: Sequence[float], point: Sequence[float],
                 weight: float = 1.0, origin: Sequence[float] | None = None):
        axis_arr, _ = _finite(axis, (3,), "axis")
        norm = float(np.linalg.norm(axis_arr))
        if norm < 1e-12:
            raise InputError("axis must be a non-zero 3-vector")
        unit = axis_arr / norm
        unit.flags.writeable = False
        target, target_list = _finite(point, (3,), "point")
        self._store(effector, weight, origin, target_list, _EYE9, unit.tolist(),
                    axis=unit, target=target)


class Distance(Goal):
    """Keep a point of the effector at `distance` [model units] from another frame or a point.

    Give either `other` (a frame name, with `other_point` in its frame) or `target` (3,),
    a world point.
    """

    kind = DISTANCE

    def __init__(self, effector: str, distance: float, other: str | None = None,
                 target: Sequence[float] | None = None, weight: float = 1.0,
                 point: Sequence[float] | None = None,
                 other_point: Sequence[float] | None = None):
        if (other is None) == (target is None):
            raise InputError("Distance needs exactly one of other= (a frame) or target=")
        if not (np.isfinite(distance) and distance >= 0):
            raise InputError(f"distance must be finite and >= 0, got {distance!r}")
        target_arr = None if target is None else _finite(target, (3,), "target")[0]
        other_arr = (_ZERO3 if other_point is None
                     else _finite(other_point, (3,), "other_point")[0])
        second = other_arr if target_arr is None else target_arr
        self._store(effector, weight, point, second.tolist(), _EYE9, _NONE3, float(distance),
                    distance=float(distance), other=other, target=target_arr,
                    other_point=other_arr)


def encode_goals(model: Model, goals: Goal | Sequence[Goal]) -> tuple[np.ndarray, np.ndarray]:
    """Stack goals into kernel arrays: ints (ng, 3) and floats (ng, GOAL_FLOATS).

    New arrays for a list of several; for one goal, alone or as the only item of a list, its
    shared `Goal.kernel_arrays`, which callers must not write into.

    Raises:
        InputError: no goals, a non-goal in the list, or an unknown effector.
    """
    if isinstance(goals, Goal):
        return goals.kernel_arrays(model)
    items = list(goals)
    if not items:
        raise InputError("goals must contain at least one goal")
    if len(items) == 1 and isinstance(items[0], Goal):
        return items[0].kernel_arrays(model)
    int_rows, float_rows = [], []
    for i, goal in enumerate(items):
        if not isinstance(goal, Goal):
            raise InputError(f"goals[{i}] is not a goal: {goal!r}")
        ints, floats = goal.kernel_arrays(model)  # (remembered: cheaper than encode)
        int_rows.append(ints)
        float_rows.append(floats)
    return np.concatenate(int_rows), np.concatenate(float_rows)


def row_count(ints: np.ndarray) -> int:
    """Number of residual rows of encoded goals."""
    return int(KIND_ROWS[ints[:, 0]].sum())
