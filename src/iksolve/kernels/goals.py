"""Compiled goal residuals and Jacobian rows, stacked for all goals.

Goal arrays (see `iksolve.goals`): ``goal_int`` (ng, 3) = kind, frame, other frame (-1);
``goal_flt`` (ng, 21) = local point [0:3], target point or other frame's local point [3:6],
target rotation row-major [6:15], local aim axis [15:18], weight [18], distance [19], and the
goal's own position tolerance [20] (negative: the solve's tolerance applies).
Residual rows are ``weight * (g - f(q))``; Jacobian rows are ``weight * df/dq``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .kinematics import jacobian
from .rotation import rotvec_from_matrix

POSITION, ORIENTATION, POSE, AIM, DISTANCE = 0, 1, 2, 3, 4
_DEGENERATE = 1e-12


@njit(cache=True)
def goal_rows(goal_int: np.ndarray) -> np.ndarray:
    """First residual row of each goal, (ng + 1,) with the total row count last."""
    out = np.zeros(goal_int.shape[0] + 1, dtype=np.int64)
    for g in range(goal_int.shape[0]):
        kind = goal_int[g, 0]
        rows = 6 if kind == POSE else (1 if kind == DISTANCE else 3)
        out[g + 1] = out[g] + rows
    return out


@njit(cache=True)
def _world_point(world: np.ndarray, frame: int, local: np.ndarray) -> np.ndarray:
    out = np.empty(3)
    for r in range(3):
        out[r] = (world[frame, r, 0] * local[0] + world[frame, r, 1] * local[1]
                  + world[frame, r, 2] * local[2] + world[frame, r, 3])
    return out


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
        kind, frame, other = goal_int[g, 0], goal_int[g, 1], goal_int[g, 2]
        w = goal_flt[g, 18]
        r0 = rows[g]
        p = _world_point(world, frame, goal_flt[g, 0:3])
        errors[g, 0] = -1.0
        errors[g, 1] = -1.0
        if kind == POSITION or kind == POSE:
            sq = 0.0
            for r in range(3):
                d = goal_flt[g, 3 + r] - p[r]
                residual[r0 + r] = w * d
                sq += d * d
            errors[g, 0] = np.sqrt(sq)
        if kind == ORIENTATION or kind == POSE:
            turn = np.empty((3, 3))
            for a in range(3):
                for b in range(3):
                    turn[a, b] = (goal_flt[g, 6 + 3 * a] * world[frame, b, 0]
                                  + goal_flt[g, 7 + 3 * a] * world[frame, b, 1]
                                  + goal_flt[g, 8 + 3 * a] * world[frame, b, 2])
            rv = rotvec_from_matrix(turn)
            off = r0 + (3 if kind == POSE else 0)
            for r in range(3):
                residual[off + r] = w * rv[r]
            errors[g, 1] = np.sqrt(rv[0] ** 2 + rv[1] ** 2 + rv[2] ** 2)
        if kind == AIM:
            axis, look, length = _aim_vectors(world, frame, goal_flt[g], p)
            dot = 0.0
            cross = np.empty(3)
            cross[0] = axis[1] * look[2] - axis[2] * look[1]
            cross[1] = axis[2] * look[0] - axis[0] * look[2]
            cross[2] = axis[0] * look[1] - axis[1] * look[0]
            for r in range(3):
                residual[r0 + r] = w * (look[r] - axis[r]) if length > _DEGENERATE else 0.0
                dot += axis[r] * look[r]
            errors[g, 1] = (np.arctan2(np.sqrt(cross[0] ** 2 + cross[1] ** 2 + cross[2] ** 2),
                                       dot) if length > _DEGENERATE else 0.0)
        if kind == DISTANCE:
            q = goal_flt[g, 3:6].copy() if other < 0 else _world_point(world, other,
                                                                         goal_flt[g, 3:6])
            dist = np.sqrt((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2)
            residual[r0] = w * (goal_flt[g, 19] - dist)
            errors[g, 0] = abs(goal_flt[g, 19] - dist)


@njit(cache=True)
def _aim_vectors(world: np.ndarray, frame: int, flt: np.ndarray,
                 p: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """World aim axis (unit), unit direction from p to the aim point, and that distance."""
    axis = np.empty(3)
    look = np.empty(3)
    for r in range(3):
        axis[r] = world[frame, r, 0] * flt[15] + world[frame, r, 1] * flt[16] + world[
            frame, r, 2] * flt[17]
        look[r] = flt[3 + r] - p[r]
    length = np.sqrt(look[0] ** 2 + look[1] ** 2 + look[2] ** 2)
    if length > _DEGENERATE:
        look /= length
    return axis, look, length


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
        kind, frame, other = goal_int[g, 0], goal_int[g, 1], goal_int[g, 2]
        w = goal_flt[g, 18]
        r0 = rows[g]
        p = _world_point(world, frame, goal_flt[g, 0:3])
        jacobian(joint_int, col_int, col_mult, col_axis, col_point, frame, p, scratch)
        if kind == POSITION or kind == POSE:
            for r in range(3):
                for v in range(nv):
                    out[r0 + r, v] = w * scratch[r, v]
        if kind == ORIENTATION or kind == POSE:
            off = r0 + (3 if kind == POSE else 0)
            for r in range(3):
                for v in range(nv):
                    out[off + r, v] = w * scratch[3 + r, v]
        if kind == AIM:
            axis, look, length = _aim_vectors(world, frame, goal_flt[g], p)
            for v in range(nv):
                wx, wy, wz = scratch[3, v], scratch[4, v], scratch[5, v]
                # d(axis)/dq = omega x axis
                da0 = wy * axis[2] - wz * axis[1]
                da1 = wz * axis[0] - wx * axis[2]
                da2 = wx * axis[1] - wy * axis[0]
                if length > _DEGENERATE:
                    # d(look)/dq = -(I - look look^T) / length * dp/dq
                    lv = look[0] * scratch[0, v] + look[1] * scratch[1, v] + look[2] * scratch[2, v]
                    dl0 = -(scratch[0, v] - look[0] * lv) / length
                    dl1 = -(scratch[1, v] - look[1] * lv) / length
                    dl2 = -(scratch[2, v] - look[2] * lv) / length
                    out[r0, v] = w * (da0 - dl0)
                    out[r0 + 1, v] = w * (da1 - dl1)
                    out[r0 + 2, v] = w * (da2 - dl2)
                else:
                    out[r0, v] = 0.0
                    out[r0 + 1, v] = 0.0
                    out[r0 + 2, v] = 0.0
        if kind == DISTANCE:
            if other < 0:
                q = goal_flt[g, 3:6].copy()
                scratch2[:, :] = 0.0
            else:
                q = _world_point(world, other, goal_flt[g, 3:6])
                jacobian(joint_int, col_int, col_mult, col_axis, col_point, other, q, scratch2)
            d = p - q
            dist = np.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
            if dist > _DEGENERATE:
                d /= dist
            else:
                d[:] = 0.0
            for v in range(nv):
                out[r0, v] = w * (d[0] * (scratch[0, v] - scratch2[0, v])
                                  + d[1] * (scratch[1, v] - scratch2[1, v])
                                  + d[2] * (scratch[2, v] - scratch2[2, v]))
