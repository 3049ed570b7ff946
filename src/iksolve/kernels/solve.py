"""The compiled solve loop for the Jacobian methods: FK, goals, step, limits, stopping, restarts.

Python (`iksolve.solve`) only packs arrays and reads the answer. Parameter vectors:

``fparams``: tolerance [units], angle tolerance [rad], max step for rotations [rad], max step
for translations [units], rest weight, damping [units], time limit [s], min progress
(relative cost decrease that counts), pinv cut (relative singular value), SDLS gamma max [rad],
target clamp [units] (largest position error a step aims to remove, inf: off).

``iparams``: method, max iterations per attempt, restarts, seed, stall iterations (steps
without progress before `local_minimum`), CG iterations.

``info`` out: status, iterations, restarts used, history length, singular flag.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .clock import monotonic_seconds
from .goals import DISTANCE, POSE, POSITION, evaluate_goals, goal_jacobian, goal_rows
from .kinematics import difference, forward_kinematics, integrate
from .steps import (
    CG,
    INVERSE,
    LM,
    PINV,
    SDLS,
    TRANSPOSE,
    cg_step,
    damped_step,
    dot,
    inverse_step,
    null_space_pull,
    sdls_step,
    svd_solve,
    transpose_step,
)

CONVERGED, LOCAL_MINIMUM, MAX_ITERATIONS, TIME_LIMIT = 0, 1, 2, 3
(F_TOL, F_ANGLE_TOL, F_STEP_ROT, F_STEP_TRANS, F_REST, F_DAMPING, F_TIME, F_PROGRESS,
 F_PINV_CUT, F_GAMMA, F_TARGET_CLAMP) = range(11)
I_METHOD, I_MAX_ITER, I_RESTARTS, I_SEED, I_STALL, I_CG = range(6)
_LM_MAX_DAMPING = 1e10
_AT_LIMIT = 1e-12


@njit(cache=True)
def converged(errors: np.ndarray, goal_flt: np.ndarray, tol: float, angle_tol: float) -> bool:
    """True when every goal's position and angle errors (ng, 2) are within tolerance.

    A goal's own position tolerance (``goal_flt[g, 20] >= 0``) replaces `tol`.
    """
    for g in range(errors.shape[0]):
        own = goal_flt[g, 20]
        if errors[g, 0] > (own if own >= 0.0 else tol) or errors[g, 1] > angle_tol:
            return False
    return True


@njit(cache=True)
def _max_errors(errors: np.ndarray) -> tuple[float, float]:
    pos = 0.0
    ang = 0.0
    for g in range(errors.shape[0]):
        pos = max(pos, errors[g, 0])
        ang = max(ang, errors[g, 1])
    return pos, ang


@njit(cache=True)
def _row_blocks(goal_int: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Row starts of 3-row effector blocks (1 row for distances), for SDLS."""
    starts = [0]
    for g in range(goal_int.shape[0]):
        kind = goal_int[g, 0]
        if kind == DISTANCE:
            starts.append(rows[g] + 1)
        elif kind == POSE:
            starts.append(rows[g] + 3)
            starts.append(rows[g] + 6)
        else:
            starts.append(rows[g] + 3)
    return np.array(starts, dtype=np.int64)


@njit(cache=True)
def _clamp_to_limits(q: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                     quat_q: np.ndarray) -> None:
    for i in range(q.shape[0]):
        if q[i] < lower[i]:
            q[i] = lower[i]
        elif q[i] > upper[i]:
            q[i] = upper[i]
    for qi in quat_q:
        norm = np.sqrt(q[qi] ** 2 + q[qi + 1] ** 2 + q[qi + 2] ** 2 + q[qi + 3] ** 2)
        q[qi:qi + 4] /= norm


@njit(cache=True)
def _clamped_residual(e: np.ndarray, goal_int: np.ndarray, goal_flt: np.ndarray,
                      rows: np.ndarray, clamp: float) -> np.ndarray:
    """Residual with each goal's position part shortened to at most `clamp` (Buss's clamping)."""
    out = e.copy()
    if not np.isfinite(clamp):
        return out
    for g in range(goal_int.shape[0]):
        kind = goal_int[g, 0]
        if kind == POSITION or kind == POSE:
            r0 = rows[g]
            limit = clamp * goal_flt[g, 18]
            norm = np.sqrt(e[r0] ** 2 + e[r0 + 1] ** 2 + e[r0 + 2] ** 2)
            if norm > limit:
                for r in range(3):
                    out[r0 + r] *= limit / norm
    return out


@njit(cache=True)
def _keep_frozen(q: np.ndarray, q0: np.ndarray, scale: np.ndarray, scalar_q: np.ndarray,
                 scalar_v: np.ndarray, quat_q: np.ndarray, quat_v: np.ndarray) -> None:
    """Put frozen coordinates (scale 0) of a random restart back to their q0 values."""
    for i in range(scalar_q.shape[0]):
        if scale[scalar_v[i]] == 0.0:
            q[scalar_q[i]] = q0[scalar_q[i]]
    for i in range(quat_q.shape[0]):
        vi = quat_v[i]
        if scale[vi] == 0.0 and scale[vi + 1] == 0.0 and scale[vi + 2] == 0.0:
            q[quat_q[i]:quat_q[i] + 4] = q0[quat_q[i]:quat_q[i] + 4]


@njit(cache=True)
def _step(method: int, jac: np.ndarray, e: np.ndarray, damping_sq: float,
          fparams: np.ndarray, iparams: np.ndarray, blocks: np.ndarray) -> tuple[np.ndarray, bool]:
    """One method's step for the scaled Jacobian; the flag says J was singular (inverse)."""
    if method == INVERSE:
        return inverse_step(jac, e)
    if method == PINV:
        return svd_solve(jac, e, fparams[F_PINV_CUT]), False
    if method == TRANSPOSE:
        return transpose_step(jac, e), False
    if method == SDLS:
        return sdls_step(jac, e, blocks, fparams[F_GAMMA]), False
    if method == CG:
        return cg_step(jac, e, iparams[I_CG]), False
    return damped_step(jac, e, damping_sq), False


@njit(cache=True)
def solve(
    q0: np.ndarray,
    joint_int: np.ndarray,
    origin: np.ndarray,
    prim_int: np.ndarray,
    prim_flt: np.ndarray,
    col_int: np.ndarray,
    col_mult: np.ndarray,
    scalar_q: np.ndarray,
    scalar_v: np.ndarray,
    quat_q: np.ndarray,
    quat_v: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    sample_lo: np.ndarray,
    sample_hi: np.ndarray,
    rest: np.ndarray,
    scale: np.ndarray,
    step_limit: np.ndarray,
    goal_int: np.ndarray,
    goal_flt: np.ndarray,
    fparams: np.ndarray,
    iparams: np.ndarray,
    q_out: np.ndarray,
    history: np.ndarray,
    info: np.ndarray,
) -> None:
    """Solve the goals from q0 (nq,); the best q goes to q_out, one row per step to history.

    Args:
        scale: (nv,) column scale of each DOF: 1/stiffness, 0 for frozen DOFs.
        step_limit: (nv,) largest change of each DOF per iteration (the step clamp).
        sample_lo, sample_hi: (nq,) ranges for random restarts.
        history: (cap, 3) out: cost, max position error, max angle error per iteration.
    """
    t_start = monotonic_seconds()
    nq, nv, nj, nc = q0.shape[0], scale.shape[0], joint_int.shape[0], col_int.shape[0]
    method = iparams[I_METHOD]
    tol, angle_tol = fparams[F_TOL], fparams[F_ANGLE_TOL]
    rows = goal_rows(goal_int)
    m = rows[-1]
    ng = goal_int.shape[0]
    blocks = _row_blocks(goal_int, rows)
    no_custom = np.empty((0, 4, 4))
    # current state and trial state
    world = np.empty((nj, 4, 4))
    col_axis = np.empty((nc, 3))
    col_point = np.empty((nc, 3))
    e = np.empty(m)
    errors = np.empty((ng, 2))
    t_world = np.empty((nj, 4, 4))
    t_axis = np.empty((nc, 3))
    t_point = np.empty((nc, 3))
    t_e = np.empty(m)
    t_errors = np.empty((ng, 2))
    jac = np.empty((m, nv))
    scratch = np.empty((6, nv))
    scratch2 = np.empty((6, nv))
    dq = np.empty(nv)
    q = np.empty(nq)
    q_new = np.empty(nq)
    to_rest = np.empty(nv)
    locked = np.zeros(nv, dtype=np.bool_)
    v_to_q = np.full(nv, -1, dtype=np.int64)
    for i in range(scalar_q.shape[0]):
        v_to_q[scalar_v[i]] = scalar_q[i]
    np.random.seed(iparams[I_SEED])

    best_cost = np.inf
    best_status = MAX_ITERATIONS
    best_done = False
    total = 0
    hist_len = 0
    singular = False
    out_of_time = False
    attempts = 0
    for attempt in range(iparams[I_RESTARTS] + 1):
        attempts = attempt
        if attempt == 0:
            q[:] = q0
        else:
            for i in range(nq):
                q[i] = np.random.uniform(sample_lo[i], sample_hi[i])
            for qi in quat_q:
                for k in range(4):
                    q[qi + k] = np.random.normal()
            _keep_frozen(q, q0, scale, scalar_q, scalar_v, quat_q, quat_v)
        _clamp_to_limits(q, lower, upper, quat_q)
        forward_kinematics(q, joint_int, origin, prim_int, prim_flt, no_custom, no_custom,
                           world, col_axis, col_point)
        evaluate_goals(world, goal_int, goal_flt, rows, e, errors)
        cost = 0.5 * dot(e, e)
        damping_sq = fparams[F_DAMPING] ** 2
        status = MAX_ITERATIONS
        stall = 0
        if hist_len < history.shape[0]:
            history[hist_len, 0] = cost
            history[hist_len, 1], history[hist_len, 2] = _max_errors(errors)
            hist_len += 1
        for _ in range(iparams[I_MAX_ITER]):
            if converged(errors, goal_flt, tol, angle_tol):
                status = CONVERGED
                break
            if monotonic_seconds() - t_start > fparams[F_TIME]:
                status = TIME_LIMIT
                out_of_time = True
                break
            goal_jacobian(world, joint_int, col_int, col_mult, col_axis, col_point, goal_int,
                          goal_flt, rows, jac, scratch, scratch2)
            if fparams[F_REST] > 0.0:
                difference(rest, q, scalar_q, scalar_v, quat_q, quat_v, to_rest)
            e_step = _clamped_residual(e, goal_int, goal_flt, rows, fparams[F_TARGET_CLAMP])
            locked[:] = False
            for _pass in range(3):
                jac_s = jac.copy()
                for v in range(nv):
                    f = 0.0 if locked[v] else scale[v]
                    for r in range(m):
                        jac_s[r, v] *= f
                # dls: damping fades with the error (Sugihara's E + w), so it stays robust far
                # from the goal and converges quadratically near it; lm adapts its own.
                lam_sq = damping_sq if method == LM else min(damping_sq,
                                                             cost + 1e-6 * damping_sq)
                step_s, flag = _step(method, jac_s, e_step, lam_sq, fparams, iparams, blocks)
                singular = singular or flag
                if fparams[F_REST] > 0.0:
                    z = np.zeros(nv)
                    for v in range(nv):
                        if scale[v] > 0.0 and not locked[v]:
                            z[v] = fparams[F_REST] * to_rest[v] / scale[v]
                    step_s += null_space_pull(jac_s, z)
                newly = False
                for v in range(nv):
                    dq[v] = 0.0 if locked[v] else step_s[v] * scale[v]
                    qi = v_to_q[v]
                    if qi >= 0 and not locked[v] and (
                            (q[qi] <= lower[qi] + _AT_LIMIT and dq[v] < 0.0)
                            or (q[qi] >= upper[qi] - _AT_LIMIT and dq[v] > 0.0)):
                        locked[v] = True
                        newly = True
                if not newly:
                    break
            beta = 1.0
            for v in range(nv):
                if abs(dq[v]) * beta > step_limit[v]:
                    beta = step_limit[v] / abs(dq[v])
            dq *= beta
            integrate(q, dq, scalar_q, scalar_v, quat_q, quat_v, q_new)
            _clamp_to_limits(q_new, lower, upper, quat_q)
            forward_kinematics(q_new, joint_int, origin, prim_int, prim_flt, no_custom,
                               no_custom, t_world, t_axis, t_point)
            evaluate_goals(t_world, goal_int, goal_flt, rows, t_e, t_errors)
            t_cost = 0.5 * dot(t_e, t_e)
            total += 1
            accept = True
            if method == LM:
                if t_cost < cost:
                    damping_sq = max(damping_sq / 3.0, 1e-12)
                else:
                    damping_sq = max(damping_sq * 4.0, 1e-12)
                    accept = False
            if accept:
                progress = cost - t_cost
                q[:] = q_new
                world[:] = t_world
                col_axis[:] = t_axis
                col_point[:] = t_point
                e[:] = t_e
                errors[:] = t_errors
                stall = stall + 1 if progress <= fparams[F_PROGRESS] * cost else 0
                cost = t_cost
            else:
                stall += 1
            if hist_len < history.shape[0]:
                history[hist_len, 0] = cost
                history[hist_len, 1], history[hist_len, 2] = _max_errors(errors)
                hist_len += 1
            if stall >= iparams[I_STALL] or damping_sq > _LM_MAX_DAMPING:
                status = LOCAL_MINIMUM
                break
        done = converged(errors, goal_flt, tol, angle_tol)
        if done:
            status = CONVERGED
        if (done and not best_done) or (done == best_done and cost < best_cost):
            best_cost = cost
            best_status = status
            best_done = done
            q_out[:] = q
        if done or out_of_time:
            break
        if monotonic_seconds() - t_start > fparams[F_TIME]:
            out_of_time = True
            break
    info[0] = TIME_LIMIT if (out_of_time and not best_done) else best_status
    info[1] = total
    info[2] = attempts
    info[3] = hist_len
    info[4] = 1 if singular else 0

