"""One solve with few arguments: `solve` of `iksolve.kernels.solve` behind a packed door.

Numba pays for every array argument of a call from Python (about 0.1 us each), and `solve`
takes 28. Here the arrays that stay fixed for a model and its options travel in two packed
vectors, and the three array outputs come back in one, so a call from Python passes seven
arrays.

``plan_int`` (int64) and ``plan_flt`` (float64) are laid out by
`iksolve.kernels.layout.pack_plan`: the model's arrays, the restart ranges, the rest pose,
column scale, step clamp and parameters. The caller makes ``out`` (float64, `out_size`) and
the call writes into it ``q_out`` (nq,), ``errors_out`` (ng, 2) and the first
`HISTORY_KEPT` ``history`` rows (rows, 3), back to back; a longer history (3% of Panda
solves) comes back as an array of its own. A compiled call that hands a new array to Python
costs about 6 us more right after another library's solve than `np.empty` and a call that
fills the array, and a kept `Result` then holds about 0.8 kB (Panda), not the 16 kB of
history room a solve may need. The scalars of ``info`` come back in the tuple with the
solve's own wall time, so Python reads no clock. Every argument is viewed without reference
counting and the views go straight to `_solve_in` (through `solve`, with 28 counted
arguments, a call cost 0.6 us more).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .clock import monotonic_seconds
from .layout import (
    I_MAX_ATTEMPT,
    I_MAX_ITER,
    I_RESTARTS,
    INFO_SIZE,
    N_HISTORY,
    N_ITERATIONS,
    N_RESTARTS,
    N_SINGULAR,
    N_STATUS,
    N_SUCCESS,
    unpack_plan,
)
from .solve import _solve_in, buffers, max_errors
from .unmanaged import unmanaged, view_of

HISTORY_KEPT = 32  # history rows that `out` holds: 97% of Panda solves, 93% of UR5 ones
HISTORY_CAP = 100_000  # history rows a solve records at most (2.4 MB), whatever its options


def out_size(nq: int, ng: int) -> int:
    """Floats of the ``out`` array of a solve of ng goals with nq joint values."""
    return nq + 2 * ng + 3 * HISTORY_KEPT


@njit(cache=True)
def solve_packed(q0: np.ndarray, plan_int: np.ndarray, plan_flt: np.ndarray,
                 seed_q: np.ndarray, seed_frames: np.ndarray, goal_int: np.ndarray,
                 goal_flt: np.ndarray, out: np.ndarray
                 ) -> tuple[np.ndarray | None, int, int, int, int, bool, bool, float, float,
                            float, float]:
    """`solve` from q0 (nq,) with the packed plan into ``out`` (module docstring).

    Returns the history (rows, 3) when it has more than `HISTORY_KEPT` rows (None when
    ``out`` holds it), status (CONVERGED exactly when the answer meets the tolerances, as
    `_solve_in` sets it), iterations, restarts used, history rows, singular, success, the
    largest position and angle error over the goals (0 where none applies), the least
    collision pair distance (inf: no pairs), and the wall time [s] from this call's start
    to its answer.
    """
    t_start = monotonic_seconds()
    # unmanaged first: every view and slice below is then free of reference counting
    q0, plan_int, plan_flt = unmanaged(q0), unmanaged(plan_int), unmanaged(plan_flt)
    seed_q, seed_frames = unmanaged(seed_q), unmanaged(seed_frames)
    goal_int, goal_flt, out = unmanaged(goal_int), unmanaged(goal_flt), unmanaged(out)
    (joint_int, prim_int, col_int, scalar_q, scalar_v, quat_q, quat_v, iparams, shape_int,
     pairs, origin, prim_flt, col_mult, lower, upper, sample_lo, sample_hi, rest, scale,
     step_limit, fparams, shape_flt) = unpack_plan(plan_int, plan_flt)
    nq, nv, nj, nc = q0.shape[0], scale.shape[0], joint_int.shape[0], col_int.shape[0]
    ng = goal_int.shape[0]
    # every step of every attempt, one of them closing in up to its cap, up to HISTORY_CAP
    room = min((iparams[I_MAX_ITER] + 1) * (iparams[I_RESTARTS] + 1)
               + iparams[I_MAX_ATTEMPT] - iparams[I_MAX_ITER], HISTORY_CAP)
    ints, pool, at = buffers(goal_int, nq, nv, nj, nc, shape_int.shape[0], pairs.shape[0],
                             3 * room + 1, INFO_SIZE)
    info = ints[ints.shape[0] - INFO_SIZE:]
    errors_out = view_of(out, nq, (ng, 2))
    history = view_of(pool, at, (room, 3))
    least = view_of(pool, at + 3 * room, (1,))
    _solve_in(ints, pool, q0, joint_int, origin, prim_int, prim_flt, col_int, col_mult,
              scalar_q, scalar_v, quat_q, quat_v, lower, upper, sample_lo, sample_hi, seed_q,
              seed_frames, rest, scale, step_limit, shape_int, shape_flt, pairs, goal_int,
              goal_flt, fparams, iparams, out[:nq], history, info, errors_out, least)
    position, angle = max_errors(errors_out)
    least_distance = least[0]  # read while the pool is alive: its views are not counted
    rows = info[N_HISTORY]
    long_history = None
    if rows <= HISTORY_KEPT:
        kept = out[nq + 2 * ng:nq + 2 * ng + 3 * rows]
        for k in range(3 * rows):
            kept[k] = pool[at + k]
    else:
        long_history = pool[at:at + 3 * rows].copy()  # a counted copy, handed to Python
    return (long_history, info[N_STATUS], info[N_ITERATIONS], info[N_RESTARTS], rows,
            info[N_SINGULAR] == 1, info[N_SUCCESS] == 1, position, angle, least_distance,
            monotonic_seconds() - t_start)
