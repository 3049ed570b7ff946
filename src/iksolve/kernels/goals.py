"""Compiled goal residuals and Jacobian rows, stacked for all goals.

Goal arrays (see `iksolve.goals`): ``goal_int`` (ng, GOAL_INTS) and ``goal_flt``
(ng, GOAL_FLOATS), their columns named in `iksolve.kernels.layout`.
Residual rows are ``weight * (g - f(q))``; Jacobian rows are ``weight * df/dq``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .kinematics import forward_kinematics, jacobian_at, jacobian_rows_at
from .layout import (
    AIM,
    DISTANCE,
    G_AXIS,
    G_DISTANCE,
    G_FRAME,
    G_KIND,
    G_OTHER,
    G_POINT,
    G_ROTATION,
    G_TARGET,
    G_TOLERANCE,
    G_WEIGHT,
    KIND_ROWS,
    ORIENTATION,
    POSE,
    POSITION,
)
from .rotation import rotvec_from_matrix_scalars

_DEGENERATE = 1e-12
POSE_OK, POSE_NOT_FINITE, POSE_NOT_ROTATION, POSE_NOT_RIGID = 0, 1, 2, 3
_ROTATION_SLACK = 1e-6  # largest defect of R R^T from the identity that counts as a rotation


@njit(cache=True)
def pose_row(matrix: np.ndarray, point: np.ndarray, weight: float, row: np.ndarray) -> int:
    """Write a pose goal's float row (1, GOAL_FLOATS) from its target (4, 4), local point (3,).

    Returns POSE_OK, or (leaving `row` unwritten) POSE_NOT_FINITE when the matrix has a NaN
    or inf, POSE_NOT_ROTATION when its 3x3 block is not orthonormal (to 1e-6) with det +1,
    POSE_NOT_RIGID when its last row is not (0, 0, 0, 1) to 1e-6. The caller makes `row`:
    a compiled call that hands a new array back to Python costs about 0.6 us more hot and
    9 us more right after another library's solve (the caches cold) than one that returns
    an int, and `np.empty` costs 0.3 and 4.
    """
    for i in range(4):
        for k in range(4):
            if not np.isfinite(matrix[i, k]):
                return POSE_NOT_FINITE
    a, b, c = matrix[0, 0], matrix[0, 1], matrix[0, 2]
    d, e, f = matrix[1, 0], matrix[1, 1], matrix[1, 2]
    g, h, i = matrix[2, 0], matrix[2, 1], matrix[2, 2]
    defect = max(abs(a * a + b * b + c * c - 1.0), abs(d * d + e * e + f * f - 1.0),
                 abs(g * g + h * h + i * i - 1.0), abs(a * d + b * e + c * f),
                 abs(a * g + b * h + c * i), abs(d * g + e * h + f * i))
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if defect > _ROTATION_SLACK or det < 0.0:
        return POSE_NOT_ROTATION
    if max(abs(matrix[3, 0]), abs(matrix[3, 1]), abs(matrix[3, 2]),
           abs(matrix[3, 3] - 1.0)) > _ROTATION_SLACK:
        return POSE_NOT_RIGID
    row[0, :] = 0.0
    for k in range(3):
        row[0, G_POINT + k] = point[k]
        row[0, G_TARGET + k] = matrix[k, 3]
        for col in range(3):
            row[0, G_ROTATION + 3 * k + col] = matrix[k, col]
    row[0, G_WEIGHT] = weight
    row[0, G_TOLERANCE] = -1.0  # no per-goal position tolerance
    return POSE_OK


@njit(cache=True)
def goal_rows(goal_int: np.ndarray) -> np.ndarray:
    """First residual row of each goal, (ng + 1,) with the total row count last."""
    out = np.zeros(goal_int.shape[0] + 1, dtype=np.int64)
    for g in range(goal_int.shape[0]):
        out[g + 1] = out[g] + KIND_ROWS[goal_int[g, G_KIND]]
    return out


@njit(cache=True, inline="always")
def _world_point(world: np.ndarray, frame: int, flt: np.ndarray, g: int,
                 at: int) -> tuple[float, float, float]:
    """World position of the local point flt[g, at:at + 3] carried by joint `frame`."""
    l0, l1, l2 = flt[g, at], flt[g, at + 1], flt[g, at + 2]
    return ((world[frame, 0, 0] * l0 + world[frame, 0, 1] * l1 + world[frame, 0, 2] * l2
             + world[frame, 0, 3]),
            (world[frame, 1, 0] * l0 + world[frame, 1, 1] * l1 + world[frame, 1, 2] * l2
             + world[frame, 1, 3]),
            (world[frame, 2, 0] * l0 + world[frame, 2, 1] * l1 + world[frame, 2, 2] * l2
             + world[frame, 2, 3]))


@njit(cache=True, inline="always")
def _other_point(world: np.ndarray, other: int, flt: np.ndarray,
                 g: int) -> tuple[float, float, float]:
    """A distance goal's second point: its world target, or its point carried by `other`."""
    if other < 0:
        return flt[g, G_TARGET], flt[g, G_TARGET + 1], flt[g, G_TARGET + 2]
    return _world_point(world, other, flt, g, G_TARGET)


@njit(cache=True, inline="always")
def _turn_rotvec(world: np.ndarray, frame: int, flt: np.ndarray,
                 g: int) -> tuple[float, float, float]:
    """Rotation vector of target @ R_frame^T, the turn still to make (no 3x3 temporary).

    Reads the arrays into scalars once: every array handed on to a compiled helper costs
    atomic reference-count updates, so the helpers called here take scalars only.
    """
    at = G_ROTATION
    t00, t01, t02 = flt[g, at], flt[g, at + 1], flt[g, at + 2]
    t10, t11, t12 = flt[g, at + 3], flt[g, at + 4], flt[g, at + 5]
    t20, t21, t22 = flt[g, at + 6], flt[g, at + 7], flt[g, at + 8]
    r00, r01, r02 = world[frame, 0, 0], world[frame, 0, 1], world[frame, 0, 2]
    r10, r11, r12 = world[frame, 1, 0], world[frame, 1, 1], world[frame, 1, 2]
    r20, r21, r22 = world[frame, 2, 0], world[frame, 2, 1], world[frame, 2, 2]
    return rotvec_from_matrix_scalars(
        t00 * r00 + t01 * r01 + t02 * r02, t00 * r10 + t01 * r11 + t02 * r12,
        t00 * r20 + t01 * r21 + t02 * r22, t10 * r00 + t11 * r01 + t12 * r02,
        t10 * r10 + t11 * r11 + t12 * r12, t10 * r20 + t11 * r21 + t12 * r22,
        t20 * r00 + t21 * r01 + t22 * r02, t20 * r10 + t21 * r11 + t22 * r12,
        t20 * r20 + t21 * r21 + t22 * r22)


@njit(cache=True)
def evaluate_goals(
    world: np.ndarray,
    goal_int: np.ndarray,
    goal_flt: np.ndarray,
    rows: np.ndarray,
    residual: np.ndarray,
    errors: np.ndarray,
) -> None:
    """Residuals (m,) and per-goal errors (ng, 2): position [units] and angle [rad], -1 if n/a."""
    for g in range(goal_int.shape[0]):
        kind, frame, other = goal_int[g, G_KIND], goal_int[g, G_FRAME], goal_int[g, G_OTHER]
        w = goal_flt[g, G_WEIGHT]
        r0 = rows[g]
        p = _world_point(world, frame, goal_flt, g, G_POINT)
        errors[g, 0] = -1.0
        errors[g, 1] = -1.0
        if kind == POSITION or kind == POSE:
            sq = 0.0
            for r in range(3):
                d = goal_flt[g, G_TARGET + r] - p[r]
                residual[r0 + r] = w * d
                sq += d * d
            errors[g, 0] = np.sqrt(sq)
        if kind == ORIENTATION or kind == POSE:
            rv = _turn_rotvec(world, frame, goal_flt, g)
            off = r0 + (3 if kind == POSE else 0)
            for r in range(3):
                residual[off + r] = w * rv[r]
            errors[g, 1] = np.sqrt(rv[0] ** 2 + rv[1] ** 2 + rv[2] ** 2)
        if kind == AIM:
            a0, a1, a2, k0, k1, k2, length = _aim_vectors(world, frame, goal_flt, g, p)
            c0 = a1 * k2 - a2 * k1
            c1 = a2 * k0 - a0 * k2
            c2 = a0 * k1 - a1 * k0
            seen = length > _DEGENERATE
            residual[r0] = w * (k0 - a0) if seen else 0.0
            residual[r0 + 1] = w * (k1 - a1) if seen else 0.0
            residual[r0 + 2] = w * (k2 - a2) if seen else 0.0
            dot = 0.0
            dot += a0 * k0
            dot += a1 * k1
            dot += a2 * k2
            errors[g, 1] = (np.arctan2(np.sqrt(c0 ** 2 + c1 ** 2 + c2 ** 2), dot)
                            if seen else 0.0)
        if kind == DISTANCE:
            q = _other_point(world, other, goal_flt, g)
            dist = np.sqrt((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2)
            residual[r0] = w * (goal_flt[g, G_DISTANCE] - dist)
            errors[g, 0] = abs(goal_flt[g, G_DISTANCE] - dist)


@njit(cache=True, inline="always")
def _aim_vectors(world: np.ndarray, frame: int, flt: np.ndarray, g: int,
                 p: tuple[float, float, float]) -> tuple[float, float, float, float, float,
                                                         float, float]:
    """World aim axis (unit), unit direction from p to the aim point, and that distance.

    Returned as scalars: axis (3), direction (3), distance.
    """
    x, y, z = flt[g, G_AXIS], flt[g, G_AXIS + 1], flt[g, G_AXIS + 2]
    a = (world[frame, 0, 0] * x + world[frame, 0, 1] * y + world[frame, 0, 2] * z,
         world[frame, 1, 0] * x + world[frame, 1, 1] * y + world[frame, 1, 2] * z,
         world[frame, 2, 0] * x + world[frame, 2, 1] * y + world[frame, 2, 2] * z)
    k0, k1, k2 = (flt[g, G_TARGET] - p[0], flt[g, G_TARGET + 1] - p[1],
                  flt[g, G_TARGET + 2] - p[2])
    length = np.sqrt(k0 ** 2 + k1 ** 2 + k2 ** 2)
    if length > _DEGENERATE:
        k0, k1, k2 = k0 / length, k1 / length, k2 / length
    return a[0], a[1], a[2], k0, k1, k2, length


@njit(cache=True)
def goal_jacobian(
    world: np.ndarray,
    joint_int: np.ndarray,
    col_int: np.ndarray,
    col_mult: np.ndarray,
    col_axis: np.ndarray,
    col_point: np.ndarray,
    goal_int: np.ndarray,
    goal_flt: np.ndarray,
    rows: np.ndarray,
    out: np.ndarray,
    scratch: np.ndarray,
    scratch2: np.ndarray,
) -> None:
    """Stacked Jacobian rows (m, nv) of all goals' f(q); scratch buffers are (6, nv)."""
    nv = out.shape[1]
    for g in range(goal_int.shape[0]):
        kind, frame, other = goal_int[g, G_KIND], goal_int[g, G_FRAME], goal_int[g, G_OTHER]
        w = goal_flt[g, G_WEIGHT]
        r0 = rows[g]
        p = _world_point(world, frame, goal_flt, g, G_POINT)
        if kind == POSITION or kind == ORIENTATION or kind == POSE:
            jacobian_rows_at(joint_int, col_int, col_mult, col_axis, col_point, frame, p[0],
                             p[1], p[2], w, out, r0 if kind != ORIENTATION else -1,
                             r0 + 3 if kind == POSE else (r0 if kind == ORIENTATION else -1))
            continue
        jacobian_at(joint_int, col_int, col_mult, col_axis, col_point, frame, p[0], p[1], p[2],
                    scratch)
        if kind == AIM:
            _aim_rows(world, frame, goal_flt, g, p, w, scratch, out, r0)
        if kind == DISTANCE:
            q = _other_point(world, other, goal_flt, g)
            if other < 0:
                scratch2[:, :] = 0.0
            else:
                jacobian_at(joint_int, col_int, col_mult, col_axis, col_point, other, q[0],
                            q[1], q[2], scratch2)
            d0, d1, d2 = p[0] - q[0], p[1] - q[1], p[2] - q[2]
            dist = np.sqrt(d0 ** 2 + d1 ** 2 + d2 ** 2)
            if dist > _DEGENERATE:
                d0, d1, d2 = d0 / dist, d1 / dist, d2 / dist
            else:
                d0, d1, d2 = 0.0, 0.0, 0.0
            for v in range(nv):
                out[r0, v] = w * (d0 * (scratch[0, v] - scratch2[0, v])
                                  + d1 * (scratch[1, v] - scratch2[1, v])
                                  + d2 * (scratch[2, v] - scratch2[2, v]))


@njit(cache=True)
def _aim_rows(world: np.ndarray, frame: int, flt: np.ndarray, g: int,
              p: tuple[float, float, float], w: float, scratch: np.ndarray, out: np.ndarray,
              r0: int) -> None:
    """An aim goal's three Jacobian rows from the point's Jacobian `scratch` (6, nv)."""
    a0, a1, a2, k0, k1, k2, length = _aim_vectors(world, frame, flt, g, p)
    for v in range(out.shape[1]):
        wx, wy, wz = scratch[3, v], scratch[4, v], scratch[5, v]
        # d(axis)/dq = omega x axis
        da0 = wy * a2 - wz * a1
        da1 = wz * a0 - wx * a2
        da2 = wx * a1 - wy * a0
        if length > _DEGENERATE:
            # d(look)/dq = -(I - look look^T) / length * dp/dq
            lv = k0 * scratch[0, v] + k1 * scratch[1, v] + k2 * scratch[2, v]
            dl0 = -(scratch[0, v] - k0 * lv) / length
            dl1 = -(scratch[1, v] - k1 * lv) / length
            dl2 = -(scratch[2, v] - k2 * lv) / length
            out[r0, v] = w * (da0 - dl0)
            out[r0 + 1, v] = w * (da1 - dl1)
            out[r0 + 2, v] = w * (da2 - dl2)
        else:
            out[r0, v] = 0.0
            out[r0 + 1, v] = 0.0
            out[r0 + 2, v] = 0.0


@njit(cache=True)
def errors_at(
    q: np.ndarray,
    joint_int: np.ndarray,
    origin: np.ndarray,
    prim_int: np.ndarray,
    prim_flt: np.ndarray,
    column_count: int,
    goal_int: np.ndarray,
    goal_flt: np.ndarray,
    errors: np.ndarray,
) -> None:
    """Per-goal position and angle errors (ng, 2) at q, for a model without custom joints."""
    world = np.empty((joint_int.shape[0], 4, 4))
    columns = np.empty((column_count, 3))
    no_custom = np.empty((0, 4, 4))
    forward_kinematics(q, joint_int, origin, prim_int, prim_flt, no_custom, no_custom, world,
                       columns, columns.copy())
    rows = goal_rows(goal_int)
    evaluate_goals(world, goal_int, goal_flt, rows, np.empty(rows[-1]), errors)
