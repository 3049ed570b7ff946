"""The attempt driver: the one set of rules every solver family's loop follows, compiled.

A solve is a run of attempts: the first from the start, the others (restarts) from
`restart_start`. A family's loop only takes steps and asks the driver what to do next:
`started` after it evaluated an attempt's start, `stepped` after each step. The driver
answers STEP (take another), RESTART (draw the next start) or STOP, and whether the state
just reported is the best of the solve so far (the family keeps it). It owns every rule:

- an attempt ends within tolerance (and the solve with it), at a local minimum
  (``stall_iterations`` steps in a row that lower the cost by at most ``min_progress`` of
  it; a step lm refused raises its damping instead, and a family that can make no step at
  all ends the attempt there itself, `end_attempt`), at a plateau (its best cost has not
  fallen by `PLATEAU_DROP` within ``plateau_steps`` steps, `PLATEAU_STEPS_PUSHING` while a
  DOF pushes against a limit), after ``max_iterations`` steps unless it is still closing in
  (its best cost fell by `PLATEAU_DROP` within the last `CLOSING_STEPS` steps: then it goes
  on, up to ``max_attempt_iterations``), or at the time limit; the
  time limit and ``max_total_iterations`` (steps over all attempts) end the solve;
- the best state is the one within tolerance, else a collision-free one (every checked pair
  at least the margin apart), else the one of lowest cost (`better`);
- the solve's status is its best attempt's, or time_limit when time ran out first, and
  converged exactly when the answer is within tolerance (`final_status`).

The driver's memory is a `iksolve.kernels.layout.DriverState`, a tuple of numbers each call
takes and returns (in compiled code it stays in registers); its parameters are the solve's
``fparams`` and ``iparams``. Compiled families call it inline; Python families through
`iksolve.solvers.attempts`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .clock import monotonic_seconds
from .layout import (
    CONVERGED,
    F_PROGRESS,
    F_TIME,
    G_FRAME,
    G_KIND,
    G_POINT,
    G_ROTATION,
    G_TARGET,
    G_TOLERANCE,
    G_WEIGHT,
    I_MAX_ATTEMPT,
    I_MAX_ITER,
    I_MAX_TOTAL,
    I_METHOD,
    I_PLATEAU,
    I_RESTARTS,
    I_STALL,
    LM,
    LOCAL_MINIMUM,
    MAX_ITERATIONS,
    ORIENTATION,
    POSE,
    POSITION,
    TIME_LIMIT,
    DriverState,
)

STEP, RESTART, STOP = 0, 1, 2  # the driver's answers
PLATEAU_DROP = 0.1  # relative fall of an attempt's best cost that counts as getting closer
PLATEAU_STEPS_PUSHING = 2
CLOSING_STEPS = 10  # an attempt whose best cost fell by PLATEAU_DROP this recently is closing in
LM_MIN_DAMPING_SQ = 1e-12
LM_MAX_DAMPING_SQ = 1e10  # lm's damping^2 above this: no step can lower the cost any more


# ----------------------------------------------------------------- rules
@njit(cache=True, inline="always")
def converged(errors: np.ndarray, goal_flt: np.ndarray, tol: float, angle_tol: float) -> bool:
    """True when every goal's position and angle errors (ng, 2) are within tolerance.

    A goal's own position tolerance (column `G_TOLERANCE`, when >= 0) replaces `tol`.
    """
    for g in range(errors.shape[0]):
        own = goal_flt[g, G_TOLERANCE]
        if errors[g, 0] > (own if own >= 0.0 else tol) or errors[g, 1] > angle_tol:
            return False
    return True


@njit(cache=True, inline="always")
def better(done: bool, free: bool, cost: float, best_done: bool, best_free: bool,
           best_cost: float) -> bool:
    """True when a state beats the best.

    Within tolerance where the best is not; else free of collisions where the best is not;
    else cheaper.
    """
    if done != best_done:
        return done
    if free != best_free:
        return free
    return cost < best_cost


@njit(cache=True, inline="always")
def final_status(status: int, success: bool) -> int:
    """The status an answer reports: converged exactly when it is within tolerance."""
    if success:
        return CONVERGED
    return LOCAL_MINIMUM if status == CONVERGED else status


@njit(cache=True, inline="always")
def lm_damping(damping_sq: float, cost: float, trial_cost: float) -> tuple[bool, float]:
    """Lm's acceptance of a trial and its next damping^2: / 3 on a decrease, * 4 otherwise."""
    if trial_cost < cost:
        return True, max(damping_sq / 3.0, LM_MIN_DAMPING_SQ)
    return False, max(damping_sq * 4.0, LM_MIN_DAMPING_SQ)


# ----------------------------------------------------------------- the driver
@njit(cache=True, inline="always")
def begin() -> DriverState:
    """The driver at the start of a solve: no attempt made yet, the clock started."""
    return DriverState(0, 0, 0, 0, 0, MAX_ITERATIONS, False, False, -1, False,
                       monotonic_seconds(), 0.0, 0.0, np.inf)


@njit(cache=True, inline="always")
def _out_of_time(d: DriverState, fparams: np.ndarray) -> bool:
    limit = fparams[F_TIME]
    return limit < np.inf and monotonic_seconds() - d.t_start > limit


@njit(cache=True, inline="always")
def _reported(d: DriverState, steps: int, total: int, stall: int, since_best: int,
              cost: float, attempt_best: float, done: bool,
              free: bool) -> tuple[DriverState, bool]:
    """The driver after a state was reported, and whether that state is now the best."""
    keep = d.best_attempt < 0 or better(done, free, cost, d.best_done, d.best_free,
                                        d.best_cost)
    return DriverState(d.attempt, steps, total, stall, since_best, d.best_status,
                       done if keep else d.best_done, free if keep else d.best_free,
                       d.attempt if keep else d.best_attempt, d.out_of_time, d.t_start, cost,
                       attempt_best, cost if keep else d.best_cost), keep


@njit(cache=True, inline="always")
def end_attempt(d: DriverState, fparams: np.ndarray, iparams: np.ndarray,
                status: int) -> tuple[DriverState, int]:
    """End the attempt with `status`: the driver, and RESTART or STOP (done, time, restarts).

    A family calls it when it can make no step at all (a zero or non-finite one, or its
    own search ended, as L-BFGS-B's does); the step is not counted.
    """
    best_status = status if d.best_attempt == d.attempt else d.best_status
    out_of_time = status == TIME_LIMIT or (
        status != CONVERGED and monotonic_seconds() - d.t_start > fparams[F_TIME])
    budget = iparams[I_MAX_TOTAL]
    more = (status != CONVERGED and not out_of_time and d.attempt < iparams[I_RESTARTS]
            and (budget <= 0 or d.total < budget))
    return DriverState(d.attempt + 1 if more else d.attempt, d.steps, d.total, d.stall,
                       d.since_best, best_status, d.best_done, d.best_free, d.best_attempt,
                       out_of_time, d.t_start, d.cost, d.attempt_best,
                       d.best_cost), RESTART if more else STOP


@njit(cache=True, inline="always")
def started(d: DriverState, fparams: np.ndarray, iparams: np.ndarray, cost: float,
            done: bool, free: bool) -> tuple[DriverState, int, bool]:
    """An attempt's start was evaluated (its cost, within tolerance, collision-free).

    Returns the driver, its answer, and whether to keep that start as the best state.
    """
    d, keep = _reported(d, 0, d.total, 0, 0, cost, cost, done, free)
    if done:
        d, answer = end_attempt(d, fparams, iparams, CONVERGED)
    elif _out_of_time(d, fparams):
        d, answer = end_attempt(d, fparams, iparams, TIME_LIMIT)
    else:
        answer = STEP
    return d, answer, keep


@njit(cache=True, inline="always")
def stepped(d: DriverState, fparams: np.ndarray, iparams: np.ndarray, cost: float,
            done: bool, free: bool, accepted: bool, pushing: bool, stuck: bool
            ) -> tuple[DriverState, int, bool]:
    """A step was taken: the driver, its answer, and whether to keep the state it left.

    Args:
        cost: the cost after the step (the state's, unchanged when the step was refused).
        done: that state is within tolerance (and collision-free).
        free: that state keeps every checked collision pair at the margin (True: none).
        accepted: the family took the step (False: it refused the trial).
        pushing: a DOF pushed against a limit in this step (the plateau rule's shorter wait).
        stuck: after this step the family can make no further progress (lm's damping past
            its cap).
    """
    stall = d.stall
    if accepted:
        stall = stall + 1 if d.cost - cost <= fparams[F_PROGRESS] * d.cost else 0
    elif iparams[I_METHOD] != LM:  # lm's refusals raise its damping, whose cap ends it
        stall += 1
    attempt_best, since_best = d.attempt_best, d.since_best + 1
    if cost < (1.0 - PLATEAU_DROP) * attempt_best:
        attempt_best, since_best = cost, 0
    plateau = iparams[I_PLATEAU]
    if pushing and plateau > PLATEAU_STEPS_PUSHING:
        plateau = PLATEAU_STEPS_PUSHING
    d, keep = _reported(d, d.steps + 1, d.total + 1, stall, since_best, cost, attempt_best,
                        done, free)
    answer = STEP
    if done:
        d, answer = end_attempt(d, fparams, iparams, CONVERGED)
    elif stuck or stall >= iparams[I_STALL] or 0 < plateau <= since_best:
        d, answer = end_attempt(d, fparams, iparams, LOCAL_MINIMUM)
    elif ((d.steps >= iparams[I_MAX_ITER]
           and (since_best >= CLOSING_STEPS or d.steps >= iparams[I_MAX_ATTEMPT]))
          or 0 < iparams[I_MAX_TOTAL] <= d.total):
        d, answer = end_attempt(d, fparams, iparams, MAX_ITERATIONS)
    elif _out_of_time(d, fparams):
        d, answer = end_attempt(d, fparams, iparams, TIME_LIMIT)
    return d, answer, keep


@njit(cache=True, inline="always")
def outcome(d: DriverState) -> tuple[int, bool]:
    """The solve's status and whether its best state is within tolerance, once STOP came."""
    if d.out_of_time and not d.best_done:
        return TIME_LIMIT, False
    return final_status(d.best_status, d.best_done), d.best_done


# ----------------------------------------------------------------- where restarts start
@njit(cache=True)
def seed_distances(seed_frames: np.ndarray, goal_int: np.ndarray, goal_flt: np.ndarray,
                   turn_weight: float) -> np.ndarray:
    """(K,) how far each stored configuration's frames (nj, 12, K) are from the goals.

    Per position or pose goal, the squared distance of its point to the target; per
    orientation or pose goal, `turn_weight` times half the squared Frobenius distance of
    the rotations (about the squared angle); each times the goal's squared weight. Aim and
    distance goals add nothing. Each inner loop runs over the K configurations, whose
    entries lie side by side (`Model.restart_table`).
    """
    count = seed_frames.shape[2]
    out = np.zeros(count)
    for g in range(goal_int.shape[0]):
        kind, frame = goal_int[g, G_KIND], goal_int[g, G_FRAME]
        w2 = goal_flt[g, G_WEIGHT] ** 2
        f = seed_frames[frame]
        if kind == POSITION or kind == POSE:
            l0, l1, l2 = goal_flt[g, G_POINT], goal_flt[g, G_POINT + 1], goal_flt[g, G_POINT + 2]
            for r in range(3):  # row r of the transform: entries 4r .. 4r + 3
                target = goal_flt[g, G_TARGET + r]
                for k in range(count):
                    d = target - (f[4 * r, k] * l0 + f[4 * r + 1, k] * l1
                                  + f[4 * r + 2, k] * l2 + f[4 * r + 3, k])
                    out[k] += w2 * (d * d)
        if kind == ORIENTATION or kind == POSE:
            half = 0.5 * turn_weight * w2
            for r in range(3):
                for c in range(3):
                    target = goal_flt[g, G_ROTATION + 3 * r + c]
                    for k in range(count):
                        d = target - f[4 * r + c, k]
                        out[k] += half * (d * d)
    return out


@njit(cache=True, inline="always")
def clamp_to_limits(q: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                    quat_q: np.ndarray) -> None:
    """Clip q (nq,) to the limits and normalise its quaternions, in place."""
    for i in range(q.shape[0]):
        if q[i] < lower[i]:
            q[i] = lower[i]
        elif q[i] > upper[i]:
            q[i] = upper[i]
    for i in range(quat_q.shape[0]):  # (an index loop: iterating an array costs references)
        qi = quat_q[i]
        norm = np.sqrt(q[qi] ** 2 + q[qi + 1] ** 2 + q[qi + 2] ** 2 + q[qi + 3] ** 2)
        for k in range(4):
            q[qi + k] /= norm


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


@njit(cache=True, inline="always")
def restart_start(attempt: int, seed_gap: np.ndarray, q: np.ndarray, q0: np.ndarray,
                  scale: np.ndarray, scalar_q: np.ndarray, scalar_v: np.ndarray,
                  quat_q: np.ndarray, quat_v: np.ndarray, lower: np.ndarray,
                  upper: np.ndarray, sample_lo: np.ndarray, sample_hi: np.ndarray,
                  seed_q: np.ndarray, seed_frames: np.ndarray, goal_int: np.ndarray,
                  goal_flt: np.ndarray, turn_weight: float, seed: int) -> np.ndarray:
    """Write into q (nq,) the start of restart `attempt` (>= 1); returns the seeds' distances.

    The stored configurations `seed_q` (K, nq) nearest the goals first (`seed_distances`,
    computed at the first restart; `seed_gap` (K,) marks the used ones), then random
    configurations in the sample ranges, numba's generator seeded with `seed` before the
    first draw. Frozen coordinates (scale 0) keep their q0 values; q ends within limits.
    """
    if attempt == 1 and seed_q.shape[0] > 0:
        seed_gap = seed_distances(seed_frames, goal_int, goal_flt, turn_weight)
    if attempt <= seed_q.shape[0]:
        nearest = np.argmin(seed_gap)
        seed_gap[nearest] = np.inf
        q[:] = seed_q[nearest]
    else:
        if attempt == seed_q.shape[0] + 1:
            np.random.seed(seed)  # only before the first draw: seeding costs microseconds
        for i in range(q.shape[0]):
            q[i] = np.random.uniform(sample_lo[i], sample_hi[i])
        for i in range(quat_q.shape[0]):
            qi = quat_q[i]
            for c in range(4):
                q[qi + c] = np.random.normal()
    _keep_frozen(q, q0, scale, scalar_q, scalar_v, quat_q, quat_v)
    clamp_to_limits(q, lower, upper, quat_q)
    return seed_gap
