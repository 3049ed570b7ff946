"""One solve with few arguments: `solve` of `iksolve.kernels.solve` behind a packed door.

Numba pays for every array argument of a call from Python (about 0.1 us each), and `solve`
takes 28. Here the arrays that stay fixed for a model and its options travel in two packed
vectors, and the three array outputs come back in one, so a call from Python passes seven
arrays.

``plan_int`` (int64): the counts ``nj, nprim, nc, nscalar, nquat, nq, nv``, then
``joint_int`` (nj, 5), ``prim_int`` (nprim, 5), ``col_int`` (nc, 2), ``scalar_q``,
``scalar_v`` (nscalar,), ``quat_q``, ``quat_v`` (nquat,) and ``iparams``, flattened in that
order. ``plan_flt`` (float64): ``origin`` (nj, 4, 4), ``prim_flt`` (nprim, 5), ``col_mult``
(nc,), ``lower``, ``upper``, ``sample_lo``, ``sample_hi``, ``rest`` (nq,), ``scale``,
``step_limit`` (nv,) and ``fparams``. The caller makes ``out`` (float64, `out_size`) and the
call writes into it ``q_out`` (nq,), ``errors_out`` (ng, 2) and the first `HISTORY_KEPT`
``history`` rows (rows, 3), back to back; a longer history (3% of Panda solves) comes back as
an array of its own. A compiled call that hands a new array to Python costs about 6 us more
right after another library's solve (24 against 17 us, 0.2 more hot) than `np.empty` and a
call that fills the array; and a kept `Result` holds about 0.8 kB (Panda), not the 16 kB of
history room a solve may need. The scalars of `solve`'s ``info`` come back in the tuple, with
the solve's own wall time, so Python reads no clock (two clock reads and a call cost about
0.4 us). Every argument is viewed without reference counting and the views go straight to
`_solve_in`: through `solve`, with 28 counted arguments, a call cost 0.6 us more.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .clock import monotonic_seconds
from .solve import I_MAX_ITER, I_RESTARTS, _solve_in, buffers, max_errors
from .unmanaged import unmanaged, view_of

COUNTS = 7  # leading counts of plan_int
INFO = 6  # entries of `solve`'s info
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
                            float]:
    """`solve` from q0 (nq,) with the packed plan into ``out`` (module docstring).

    Returns the history (rows, 3) when it has more than `HISTORY_KEPT` rows (None when
    ``out`` holds it), status (CONVERGED exactly when the answer meets the tolerances, as
    `_solve_in` sets it), iterations, restarts used, history rows, singular, success, the
    largest position and angle error over the goals (0 where none applies), and the wall
    time [s] from this call's start to its answer.
    """
    t_start = monotonic_seconds()
    # unmanaged first: every view and slice below is then free of reference counting
    q0, plan_int, plan_flt = unmanaged(q0), unmanaged(plan_int), unmanaged(plan_flt)
    seed_q, seed_frames = unmanaged(seed_q), unmanaged(seed_frames)
    goal_int, goal_flt, out = unmanaged(goal_int), unmanaged(goal_flt), unmanaged(out)
    nj, nprim, nc, nscalar, nquat, nq, nv = plan_int[:COUNTS]
    at = COUNTS
    joint_int = view_of(plan_int, at, (nj, 5))
    at += nj * 5
    prim_int = view_of(plan_int, at, (nprim, 5))
    at += nprim * 5
    col_int = view_of(plan_int, at, (nc, 2))
    at += nc * 2
    scalar_q = plan_int[at:at + nscalar]
    scalar_v = plan_int[at + nscalar:at + 2 * nscalar]
    at += 2 * nscalar
    quat_q = plan_int[at:at + nquat]
    quat_v = plan_int[at + nquat:at + 2 * nquat]
    iparams = plan_int[at + 2 * nquat:]
    origin = view_of(plan_flt, 0, (nj, 4, 4))
    at = nj * 16
    prim_flt = view_of(plan_flt, at, (nprim, 5))
    at += nprim * 5
    col_mult = plan_flt[at:at + nc]
    at += nc
    lower = plan_flt[at:at + nq]
    upper = plan_flt[at + nq:at + 2 * nq]
    sample_lo = plan_flt[at + 2 * nq:at + 3 * nq]
    sample_hi = plan_flt[at + 3 * nq:at + 4 * nq]
    rest = plan_flt[at + 4 * nq:at + 5 * nq]
    at += 5 * nq
    scale = plan_flt[at:at + nv]
    step_limit = plan_flt[at + nv:at + 2 * nv]
    fparams = plan_flt[at + 2 * nv:]
    ng = goal_int.shape[0]
    # every step of every attempt, up to HISTORY_CAP (the first ones)
    room = min((iparams[I_MAX_ITER] + 1) * (iparams[I_RESTARTS] + 1), HISTORY_CAP)
    ints, pool, at = buffers(goal_int, nq, nv, nj, nc, 3 * room, INFO)
    info = ints[ints.shape[0] - INFO:]
    errors_out = view_of(out, nq, (ng, 2))
    history = view_of(pool, at, (room, 3))
    _solve_in(ints, pool, q0, joint_int, origin, prim_int, prim_flt, col_int, col_mult,
              scalar_q, scalar_v, quat_q, quat_v, lower, upper, sample_lo, sample_hi, seed_q,
              seed_frames, rest, scale, step_limit, goal_int, goal_flt, fparams, iparams,
              out[:nq], history, info, errors_out)
    position, angle = max_errors(errors_out)
    rows = info[3]
    long_history = None
    if rows <= HISTORY_KEPT:
        kept = out[nq + 2 * ng:nq + 2 * ng + 3 * rows]
        for k in range(3 * rows):
            kept[k] = pool[at + k]
    else:
        long_history = pool[at:at + 3 * rows].copy()  # a counted copy, handed to Python
    return (long_history, info[0], info[1], info[2], rows, info[4] == 1, info[5] == 1,
            position, angle, monotonic_seconds() - t_start)
