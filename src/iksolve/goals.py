"""Goals for end effectors: what a solve should reach, each with a weight and a point offset.

Every goal contributes residual rows ``e = g - f(q)`` and Jacobian rows ``df/dq`` to one
stacked system. Rows are multiplied by the goal's weight. Orientation errors are rotation
vectors: world-frame ``log(R_target · R^T)``, the same rotation as ``log(E^-1 G)`` expressed
in the world.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .errors import InputError
from .model import Model

POSITION, ORIENTATION, POSE, AIM, DISTANCE = 0, 1, 2, 3, 4
ROWS = {POSITION: 3, ORIENTATION: 3, POSE: 6, AIM: 3, DISTANCE: 1}
_EYE3 = np.eye(3)
GOAL_FLOATS = 21  # layout: see kernels/goals.py


def _finite(value: Sequence[float] | np.ndarray, shape: tuple[int, ...], what: str) -> np.ndarray:
    """A finite float array of `shape`; InputError naming `what` otherwise."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise InputError(f"{what} must have shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InputError(f"{what} contains NaN or inf")
    return arr


def _rotation(value: np.ndarray, what: str) -> np.ndarray:
    """A proper 3x3 rotation (from a 3x3 or the rotation block of a 4x4); InputError if not."""
    arr = np.asarray(value, dtype=float)
    if arr.shape == (4, 4):
        arr = arr[:3, :3]
    rot = _finite(arr, (3, 3), what)
    if np.abs(rot @ rot.T - _EYE3).max() > 1e-6 or np.linalg.det(rot) < 0:
        raise InputError(f"{what} is not a rotation matrix (orthonormal, det +1)")
    return rot


class Goal:
    """Base of all goals: an effector frame, a weight, and an optional local point.

    Args:
        effector: frame name.
        weight: multiplies the goal's residual rows (> 0).
        point: (3,) point in the effector's frame the goal is about (default its origin).
    """

    kind: int = POSITION

    def __init__(self, effector: str, weight: float = 1.0,
                 point: Sequence[float] | None = None):
        if not isinstance(effector, str | int):
            raise InputError(f"effector must be a frame name, got {effector!r}")
        self.effector = effector
        if not (np.isfinite(weight) and weight > 0):
            raise InputError(f"weight must be finite and > 0, got {weight!r}")
        self.weight = float(weight)
        self.point = np.zeros(3) if point is None else _finite(point, (3,), "point")

    def encode(self, model: Model) -> tuple[np.ndarray, np.ndarray]:
        """Integer row (kind, frame, other frame) and float row of this goal for the kernels."""
        ints = np.array([self.kind, model.frame_index(self.effector), -1], dtype=np.int64)
        floats = np.zeros(GOAL_FLOATS)
        floats[0:3] = self.point
        floats[6:15] = _EYE3.ravel()
        floats[18] = self.weight
        floats[20] = -1.0  # no per-goal position tolerance: use the solve's
        return ints, floats

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.effector!r}, weight={self.weight})"


class Position(Goal):
    """Move a point of the effector to a world `target` (3,) [model units]."""

    kind = POSITION

    def __init__(self, effector: str, target: Sequence[float], weight: float = 1.0,
                 point: Sequence[float] | None = None):
        super().__init__(effector, weight, point)
        self.target = _finite(target, (3,), "target")

    def encode(self, model: Model) -> tuple[np.ndarray, np.ndarray]:
        """See `Goal.encode`."""
        ints, floats = super().encode(model)
        floats[3:6] = self.target
        return ints, floats


class Orientation(Goal):
    """Turn the effector to a world rotation `target` (3x3, or the rotation of a 4x4)."""

    kind = ORIENTATION

    def __init__(self, effector: str, target: np.ndarray, weight: float = 1.0):
        super().__init__(effector, weight)
        self.target = _rotation(target, "target")

    def encode(self, model: Model) -> tuple[np.ndarray, np.ndarray]:
        """See `Goal.encode`."""
        ints, floats = super().encode(model)
        floats[6:15] = self.target.ravel()
        return ints, floats


class Pose(Goal):
    """Reach a full world pose `target` (4x4): position of the point and orientation."""

    kind = POSE

    def __init__(self, effector: str, target: np.ndarray, weight: float = 1.0,
                 point: Sequence[float] | None = None):
        super().__init__(effector, weight, point)
        matrix = _finite(target, (4, 4), "target")
        self.target = matrix.copy()
        self.target[:3, :3] = _rotation(matrix, "target")

    def encode(self, model: Model) -> tuple[np.ndarray, np.ndarray]:
        """See `Goal.encode`."""
        ints, floats = super().encode(model)
        floats[3:6] = self.target[:3, 3]
        floats[6:15] = self.target[:3, :3].ravel()
        return ints, floats


class Aim(Goal):
    """Point the effector's local `axis` (3,) at a world `point` (3,) (a look-at goal).

    `origin` (3,) is where the axis starts, in the effector frame (default its origin).
    """

    kind = AIM

    def __init__(self, effector: str, axis: Sequence[float], point: Sequence[float],
                 weight: float = 1.0, origin: Sequence[float] | None = None):
        super().__init__(effector, weight, origin)
        axis_arr = _finite(axis, (3,), "axis")
        norm = float(np.linalg.norm(axis_arr))
        if norm < 1e-12:
            raise InputError("axis must be a non-zero 3-vector")
        self.axis = axis_arr / norm
        self.target = _finite(point, (3,), "point")

    def encode(self, model: Model) -> tuple[np.ndarray, np.ndarray]:
        """See `Goal.encode`."""
        ints, floats = super().encode(model)
        floats[3:6] = self.target
        floats[15:18] = self.axis
        return ints, floats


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
        super().__init__(effector, weight, point)
        if (other is None) == (target is None):
            raise InputError("Distance needs exactly one of other= (a frame) or target=")
        if not (np.isfinite(distance) and distance >= 0):
            raise InputError(f"distance must be finite and >= 0, got {distance!r}")
        self.distance = float(distance)
        self.other = other
        self.target = None if target is None else _finite(target, (3,), "target")
        self.other_point = (np.zeros(3) if other_point is None
                            else _finite(other_point, (3,), "other_point"))

    def encode(self, model: Model) -> tuple[np.ndarray, np.ndarray]:
        """See `Goal.encode`."""
        ints, floats = super().encode(model)
        if self.other is not None:
            ints[2] = model.frame_index(self.other, "other")
            floats[3:6] = self.other_point
        else:
            floats[3:6] = self.target  # type: ignore[assignment]
        floats[19] = self.distance
        return ints, floats


def encode_goals(model: Model, goals: Goal | Sequence[Goal]) -> tuple[np.ndarray, np.ndarray]:
    """Stack goals into kernel arrays: ints (ng, 3) and floats (ng, GOAL_FLOATS).

    Raises:
        InputError: no goals, a non-goal in the list, or an unknown effector.
    """
    items = [goals] if isinstance(goals, Goal) else list(goals)
    if not items:
        raise InputError("goals must contain at least one goal")
    ints = np.zeros((len(items), 3), dtype=np.int64)
    floats = np.zeros((len(items), GOAL_FLOATS))
    for i, goal in enumerate(items):
        if not isinstance(goal, Goal):
            raise InputError(f"goals[{i}] is not a goal: {goal!r}")
        ints[i], floats[i] = goal.encode(model)
    return ints, floats


def row_count(ints: np.ndarray) -> int:
    """Number of residual rows of encoded goals."""
    return int(sum(ROWS[int(k)] for k in ints[:, 0]))
