"""The Jacobian methods (inverse, pinv, transpose, dls, sdls, lm, cg) through the compiled loop."""

from __future__ import annotations

import time

import numpy as np

from ..errors import InputError
from ..goals import row_count
from ..kernels import goals as kgoals
from ..kernels import solve as ks
from ..kernels import steps
from ..model import Model
from .options import Options
from .result import STATUSES, Result

METHODS = {"inverse": steps.INVERSE, "pinv": steps.PINV, "transpose": steps.TRANSPOSE,
           "dls": steps.DLS, "sdls": steps.SDLS, "lm": steps.LM, "cg": steps.CG}


def _step_limits(model: Model, options: Options) -> np.ndarray:
    """(nv,) the per-iteration clamp: max_step for rotations, scaled for translations."""
    return np.where(model.rotational, options.max_step,
                    options.max_step * model.characteristic_length)


def _parameters(model: Model, options: Options, method: str) -> tuple[np.ndarray, np.ndarray]:
    damping = options.damping
    if damping is None:
        damping = 0.01 * model.characteristic_length
    fparams = np.array([
        options.tolerance, options.angle_tolerance, options.max_step,
        options.max_step * model.characteristic_length, options.rest_weight, damping,
        np.inf if options.time_limit is None else options.time_limit, options.min_progress,
        options.pinv_cut, options.sdls_gamma,
        np.inf if options.target_clamp is None else options.target_clamp,
    ])
    iparams = np.array([
        METHODS[method], options.max_iterations, options.restarts, options.seed,
        options.stall_iterations, options.cg_iterations or model.dof_count,
    ], dtype=np.int64)
    return fparams, iparams


def goal_errors(model: Model, q: np.ndarray, goal_int: np.ndarray,
                goal_flt: np.ndarray) -> np.ndarray:
    """(ng, 2) position and angle error of each goal at q (-1 where not applicable).

    Compiled in one call; models with custom joints go through `Model.fk_array`.
    """
    errors = np.empty((goal_int.shape[0], 2))
    if model.has_custom:
        rows = kgoals.goal_rows(goal_int)
        kgoals.evaluate_goals(model.fk_array(q), goal_int, goal_flt, rows,
                              np.empty(rows[-1]), errors)
    else:
        kgoals.errors_at(q, model._joint_int, model._origin, model._prim_int, model._prim_flt,
                         len(model._col_int), goal_int, goal_flt, errors)
    return errors


def within_tolerance(errors: np.ndarray, goal_flt: np.ndarray, options: Options) -> bool:
    """True when per-goal errors (ng, 2) meet the tolerances (a goal's own, else the solve's)."""
    for (position, angle), own in zip(errors.tolist(), goal_flt[:, 20].tolist(), strict=True):
        if position > (own if own >= 0 else options.tolerance) or angle > options.angle_tolerance:
            return False
    return True


def solve_jacobian(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                   method: str, options: Options, scale: np.ndarray) -> Result:
    """Run the compiled loop for one of `METHODS`; see `iksolve.solve`.

    Raises:
        InputError: `inverse` with a non-square system, or a model with custom joints.
    """
    if model.has_custom:
        raise InputError(f"method {method!r}: models with custom joints are not compiled; "
                         "use method='lbfgsb'")
    active = int(np.count_nonzero(scale))
    if method == "inverse" and row_count(goal_int) != active:
        raise InputError(f"method 'inverse' needs a square system: {row_count(goal_int)} goal "
                         f"rows vs {active} free DOFs; use 'pinv' or 'dls'")
    q_out = q0.copy()
    info = np.zeros(5, dtype=np.int64)
    history = np.zeros(((options.max_iterations + 1) * (options.restarts + 1), 3))
    start = time.perf_counter()
    if active == 0:  # nothing can move: the start is the answer
        info[0] = 1  # local_minimum unless the goals already hold (see below)
        return _result(model, goal_int, goal_flt, q_out, method, options, history[:0], info,
                       time.perf_counter() - start)
    fparams, iparams = _parameters(model, options, method)
    lo, hi = model._sample_range
    step_limits = _step_limits(model, options)
    ks.solve(q0, model._joint_int, model._origin, model._prim_int, model._prim_flt,
             model._col_int, model._col_mult, model._scalar_q, model._scalar_v, model._quat_q,
             model._quat_v, model.lower, model.upper, lo, hi, model._rest, scale,
             step_limits, goal_int, goal_flt, fparams, iparams, q_out,
             history, info)
    return _result(model, goal_int, goal_flt, q_out, method, options,
                   history[:int(info[3])].copy(), info, time.perf_counter() - start)


def _result(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q: np.ndarray,
            method: str, options: Options, history: np.ndarray, info: np.ndarray,
            elapsed: float) -> Result:
    """The `Result` at q, with success and errors measured there and an honest status."""
    errors = goal_errors(model, q, goal_int, goal_flt)
    success = within_tolerance(errors, goal_flt, options)
    status = STATUSES[int(info[0])]
    if success:
        status = "converged"
    elif status == "converged":
        status = "local_minimum"
    return Result(q=q, success=success, status=status, iterations=int(info[1]),
                  position_error=float(max(errors[:, 0].max(), 0.0)),
                  angle_error=float(max(errors[:, 1].max(), 0.0)),
                  history=history, method=method, restarts=int(info[2]), time=elapsed,
                  singular=bool(info[4]), goal_errors=errors)
