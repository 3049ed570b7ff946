"""Compiled cyclic coordinate descent: a sweep, and an attempt of sweeps (`iksolve.solvers.ccd`).

A sweep visits its steps in order; each step moves one unit (a rotation or translation DOF,
or a quaternion joint's three) to its closed-form best value for the goals it moves, with
every other DOF held, and keeps the move only when the cost ``0.5*|e|^2`` does not rise.

``steps`` (ns, 4) int64: unit kind (ROTATION, TRANSLATION or QUATERNION of
`iksolve.joints`), its (first) Jacobian column, its q index (the quaternion's w), its
(first) tangent index. ``moves`` (ns, ng) int64: 1 where the step's unit moves goal g's
effector. ``state`` is the configuration and everything evaluated at it, updated in place:
q (nq,), world (nj, 4, 4), col_axis and col_point (nc, 3), residual (m,), errors (ng, 2).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..joints import QUATERNION, TRANSLATION
from .attempts import STEP, clamp_to_limits, converged, stepped
from .clock import monotonic_seconds
from .goals import _world_point, evaluate_goals
from .kinematics import difference, forward_kinematics, integrate
from .layout import (
    F_ANGLE_TOL,
    F_TIME,
    F_TOL,
    G_FRAME,
    G_KIND,
    G_POINT,
    G_ROTATION,
    G_TARGET,
    G_WEIGHT,
    ORIENTATION,
    POSE,
    POSITION,
    DriverState,
)
from .rotation import best_rotation, nearest_angle, rotvec_from_matrix
from .solve import max_errors


@njit(cache=True)
def _unit_step(s: int, steps: np.ndarray, moves: np.ndarray, goal_int: np.ndarray,
               goal_flt: np.ndarray, lower: np.ndarray, upper: np.ndarray, scale: np.ndarray,
               scalar_q: np.ndarray, scalar_v: np.ndarray, quat_q: np.ndarray,
               quat_v: np.ndarray, q: np.ndarray, world: np.ndarray, col_axis: np.ndarray,
               col_point: np.ndarray, dq: np.ndarray, out: np.ndarray) -> None:
    """Write into `out` (nq,) the configuration after step s's best move from `q`."""
    kind, column, coord, dof = steps[s, 0], steps[s, 1], steps[s, 2], steps[s, 3]
    axis = col_axis[column]
    pivot = col_point[column]
    corr = np.zeros((3, 3))
    shift, weights = 0.0, 0.0
    for g in range(goal_int.shape[0]):
        if moves[s, g] == 0:
            continue
        goal_kind, frame, w = goal_int[g, G_KIND], goal_int[g, G_FRAME], goal_flt[g, G_WEIGHT]
        if goal_kind == POSITION or goal_kind == POSE:
            point = _world_point(world, frame, goal_flt, g, G_POINT)
            weight = w * w
            if kind == TRANSLATION:
                for i in range(3):
                    shift += weight * (goal_flt[g, G_TARGET + i] - point[i]) * axis[i]
                weights += weight
            else:  # pairs: from the pivot to the point as it is, and as wanted
                for i in range(3):
                    for k in range(3):
                        corr[i, k] += weight * (point[i] - pivot[i]) * (
                            goal_flt[g, G_TARGET + k] - pivot[k])
        if (goal_kind == ORIENTATION or goal_kind == POSE) and kind != TRANSLATION:
            # the frame axes R[:, k] should be T[:, k]: sum_k R[:, k] T[:, k]^T = R T^T
            weight = 0.5 * w * w
            for i in range(3):
                for k in range(3):
                    for j in range(3):
                        corr[i, k] += (weight * world[frame, i, j]
                                       * goal_flt[g, G_ROTATION + 3 * k + j])
    for i in range(q.shape[0]):
        out[i] = q[i]
    if kind == TRANSLATION:
        if weights > 0.0:
            out[coord] = min(max(q[coord] + shift / weights, lower[coord]), upper[coord])
    elif kind == QUATERNION:  # the best-fit turn, as a body-frame step of the joint
        turn = rotvec_from_matrix(best_rotation(corr))
        dq[:] = 0.0
        for k in range(3):
            if scale[dof + k] > 0.0:
                for i in range(3):
                    dq[dof + k] += col_axis[column + k, i] * turn[i]
        integrate(q, dq, scalar_q, scalar_v, quat_q, quat_v, out)
    else:  # a hinge: atan2 of the pairs projected on the plane normal to the axis
        cross_x, cross_y = corr[1, 2] - corr[2, 1], corr[2, 0] - corr[0, 2]
        cross_z = corr[0, 1] - corr[1, 0]
        along = 0.0
        for i in range(3):
            for k in range(3):
                along += axis[i] * corr[i, k] * axis[k]
        turn = np.arctan2(axis[0] * cross_x + axis[1] * cross_y + axis[2] * cross_z,
                          corr[0, 0] + corr[1, 1] + corr[2, 2] - along)
        out[coord] = nearest_angle(q[coord], q[coord] + turn, lower[coord], upper[coord])


@njit(cache=True)
def ccd_sweep(state: tuple[np.ndarray, ...], problem: tuple[np.ndarray, ...],
              seconds: float) -> float:
    """One sweep over the steps from `state` (module docstring), in place; returns its cost.

    A step whose move would raise the cost is undone. No step starts after `seconds` [s]
    from the call (inf: no limit). `problem`: ``joint_int, origin, prim_int, prim_flt,
    scalar_q, scalar_v, quat_q, quat_v, lower, upper, scale`` (the model and the column
    scale), ``goal_int, goal_flt, rows`` (the goals and their first residual rows, (ng + 1,))
    and ``steps, moves``.
    """
    q, world, col_axis, col_point, residual, errors = state
    (joint_int, origin, prim_int, prim_flt, scalar_q, scalar_v, quat_q, quat_v, lower, upper,
     scale, goal_int, goal_flt, rows, steps, moves) = problem
    deadline = monotonic_seconds() + seconds
    no_custom = np.zeros((0, 4, 4))
    cost = 0.5 * np.sum(residual * residual)
    trial_q = np.empty_like(q)
    trial_world, trial_axis = np.empty_like(world), np.empty_like(col_axis)
    trial_point, trial_residual = np.empty_like(col_point), np.empty_like(residual)
    trial_errors = np.empty_like(errors)
    dq = np.empty(scale.shape[0])
    for s in range(steps.shape[0]):
        if monotonic_seconds() > deadline:
            break
        _unit_step(s, steps, moves, goal_int, goal_flt, lower, upper, scale, scalar_q,
                   scalar_v, quat_q, quat_v, q, world, col_axis, col_point, dq, trial_q)
        forward_kinematics(trial_q, joint_int, origin, prim_int, prim_flt, no_custom,
                           no_custom, trial_world, trial_axis, trial_point)
        evaluate_goals(trial_world, goal_int, goal_flt, rows, trial_residual, trial_errors)
        trial_cost = 0.5 * np.sum(trial_residual * trial_residual)
        if trial_cost <= cost:
            cost = trial_cost
            q[:] = trial_q
            world[:] = trial_world
            col_axis[:] = trial_axis
            col_point[:] = trial_point
            residual[:] = trial_residual
            errors[:] = trial_errors
    return cost


PATTERN_FACTORS = (3.0, 1.0)  # extrapolations of a sweep's move tried after it, longest first


@njit(cache=True)
def _pattern_move(state: tuple[np.ndarray, ...], problem: tuple[np.ndarray, ...],
                  before: np.ndarray, cost: float) -> float:
    """Extrapolate the sweep that led from `before` (nq,) to `state`; returns the cost.

    Hooke & Jeeves's pattern move: coordinate descent zig-zags down a narrow valley, and
    the sweep's whole move points along it. The first of ``q + f (q - before)``,
    f in `PATTERN_FACTORS` (clamped to the limits), that lowers the cost is taken, in
    place; else nothing changes. Of 20 arm7 pose goals from the rest pose, the median
    attempt that converged took 61 sweeps instead of 165.
    """
    q, world, col_axis, col_point, residual, errors = state
    (joint_int, origin, prim_int, prim_flt, scalar_q, scalar_v, quat_q, quat_v, lower, upper,
     scale, goal_int, goal_flt, rows, _, _) = problem
    move = np.empty(scale.shape[0])
    difference(q, before, scalar_q, scalar_v, quat_q, quat_v, move)
    no_custom = np.zeros((0, 4, 4))
    trial_q, trial_world = np.empty_like(q), np.empty_like(world)
    trial_axis, trial_point = np.empty_like(col_axis), np.empty_like(col_point)
    trial_residual, trial_errors = np.empty_like(residual), np.empty_like(errors)
    step = np.empty_like(move)
    for f in PATTERN_FACTORS:
        for i in range(move.shape[0]):
            step[i] = f * move[i]
        integrate(q, step, scalar_q, scalar_v, quat_q, quat_v, trial_q)
        clamp_to_limits(trial_q, lower, upper, quat_q)
        forward_kinematics(trial_q, joint_int, origin, prim_int, prim_flt, no_custom,
                           no_custom, trial_world, trial_axis, trial_point)
        evaluate_goals(trial_world, goal_int, goal_flt, rows, trial_residual, trial_errors)
        trial_cost = 0.5 * np.sum(trial_residual * trial_residual)
        if trial_cost < cost:
            q[:], world[:], col_axis[:] = trial_q, trial_world, trial_axis
            col_point[:], residual[:], errors[:] = trial_point, trial_residual, trial_errors
            return trial_cost
    return cost


@njit(cache=True)
def ccd_attempt(state: tuple[np.ndarray, ...], problem: tuple[np.ndarray, ...],
                drive: DriverState, fparams: np.ndarray, iparams: np.ndarray,
                history: np.ndarray, best: tuple[np.ndarray, ...]
                ) -> tuple[DriverState, int, int, bool]:
    """Sweeps from `state` until the attempt driver (`iksolve.kernels.attempts`) says stop.

    `drive` has seen the attempt's start (``started``); each sweep is a step. `state` and
    `best` are tuples of arrays as in `ccd_sweep` (with its `problem`): `state` ends at the
    last sweep, `best` gets every state the driver keeps. `history` (rows, 3) gets a row per
    sweep as long as it has room. Returns the driver, its answer (RESTART or STOP), the rows
    written and whether a state was kept.
    """
    q, world, col_axis, col_point, residual, errors = state
    goal_flt = problem[12]
    tol, angle_tol = fparams[F_TOL], fparams[F_ANGLE_TOL]
    action, rows, kept = STEP, 0, False
    before = np.empty_like(q)
    while action == STEP:
        seconds = fparams[F_TIME] - (monotonic_seconds() - drive.t_start)
        before[:] = q
        cost = ccd_sweep(state, problem, seconds)
        if monotonic_seconds() - drive.t_start < fparams[F_TIME]:
            cost = _pattern_move(state, problem, before, cost)
        if rows < history.shape[0]:
            history[rows, 0] = cost
            history[rows, 1], history[rows, 2] = max_errors(errors)
            rows += 1
        drive, action, keep = stepped(drive, fparams, iparams, cost,
                                      converged(errors, goal_flt, tol, angle_tol), True, True,
                                      False, False)
        if keep:
            best_q, best_world, best_axis, best_point, best_residual, best_errors = best
            best_q[:], best_world[:], best_axis[:] = q, world, col_axis
            best_point[:], best_residual[:], best_errors[:] = col_point, residual, errors
            kept = True
    return drive, action, rows, kept
