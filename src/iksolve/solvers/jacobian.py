"""The Jacobian methods (inverse, pinv, transpose, dls, sdls, lm, cg) through the compiled loop."""

from __future__ import annotations

from dataclasses import dataclass
from time import perf_counter

import numpy as np

from ..errors import InputError
from ..goals import row_count
from ..kernels import goals as kgoals
from ..kernels import layout, single
from ..kernels.attempts import converged
from ..model import Model
from .collision import collision_tables
from .memo import restart_table
from .options import Options, kernel_parameters
from .result import BufferResult, Result

METHODS = layout.JACOBIAN_CODES


def _step_limits(model: Model, options: Options) -> np.ndarray:
    """(nv,) the per-iteration clamp: max_step for rotations, scaled for translations."""
    return np.where(model.rotational, options.max_step,
                    options.max_step * model.characteristic_length)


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
        arrays = model.arrays
        kgoals.errors_at(q, arrays.joint_int, arrays.origin, arrays.prim_int, arrays.prim_flt,
                         len(arrays.col_int), goal_int, goal_flt, errors)
    return errors


def within_tolerance(errors: np.ndarray, goal_flt: np.ndarray, options: Options) -> bool:
    """True when per-goal errors (ng, 2) meet the tolerances (a goal's own, else the solve's)."""
    return bool(converged(errors, goal_flt, options.tolerance, options.angle_tolerance))


@dataclass(frozen=True)
class Plan:
    """What a compiled solve needs beyond the goals and the start: fixed per model and options.

    Attributes:
        method: one of `METHODS`.
        options: the checked options.
        free: number of DOFs the solve may move (scale > 0).
        direct: True when `iksolve.solve` may run the plan as it is (no fallback, no camera,
            no collision checks).
        fast: True when one goal may go straight to `run_packed`: direct, a DOF free to move,
            and not `inverse` (whose system must first be checked square).
        model_arrays: the kernel's model arguments, ``joint_int`` to ``upper``.
        search: the kernel's arguments ``sample_lo`` to ``pairs`` (restart ranges and
            seeds, rest pose, column scale, step clamp, collision tables).
        pair_names: per checked collision pair ``(frame_a, other)`` (`collision_tables`).
        params: the kernel's ``(fparams, iparams)``.
        packed: the same arrays packed for `iksolve.kernels.single.solve_packed`:
            ``(plan_int, plan_flt, seed_q, seed_frames)``.
    """

    method: str
    options: Options
    free: int
    direct: bool
    fast: bool
    model_arrays: tuple[np.ndarray, ...]
    search: tuple[np.ndarray, ...]
    params: tuple[np.ndarray, np.ndarray]
    packed: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    pair_names: list[tuple]

    @property
    def collision_tables(self) -> tuple[np.ndarray, ...]:
        """``(shape_int, shape_flt, pairs)`` of the solve (`iksolve.kernels.collision`)."""
        return self.search[-3:]


def _pack(model: Model, search: tuple[np.ndarray, ...],
          params: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, ...]:
    """The arguments of `iksolve.kernels.single.solve_packed` from the kernel's separate ones."""
    (sample_lo, sample_hi, seed_q, seed_frames, rest, scale, step_limit, shape_int, shape_flt,
     pairs) = search
    plan_int, plan_flt = layout.pack_plan({
        **model.arrays._asdict(), "sample_lo": sample_lo, "sample_hi": sample_hi, "rest": rest,
        "scale": scale, "step_limit": step_limit, "fparams": params[0], "iparams": params[1],
        "shape_int": shape_int, "shape_flt": shape_flt, "pairs": pairs})
    return plan_int, plan_flt, seed_q, seed_frames


def check_compiled(model: Model, method: str) -> None:
    """InputError when `model` has custom joints, which the compiled `method` cannot move."""
    if model.has_custom:
        raise InputError(f"method {method!r}: models with custom joints are not compiled; "
                         "use method='lbfgsb'")


def make_plan(model: Model, method: str, options: Options, scale: np.ndarray) -> Plan:
    """The `Plan` of `method` on `model` with `options` and column `scale` (nv,).

    Raises:
        InputError: a model with custom joints (not compiled).
    """
    check_compiled(model, method)
    model_arrays = tuple(model.arrays)
    tables, pair_names = collision_tables(model, options.obstacles, options.self_collision,
                                          scale)
    search = (*model._sample_range, *restart_table(model, options.seed), model._rest, scale,
              _step_limits(model, options), *tables)
    params = kernel_parameters(model, options, method)
    free = int(np.count_nonzero(scale))
    direct = options.fallback is None and options.camera is None and not pair_names
    return Plan(method, options, free, direct, direct and free > 0 and method != "inverse",
                model_arrays, search, params, _pack(model, search, params), pair_names)


def solve_planned(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                  plan: Plan) -> Result:
    """Run the compiled loop of `plan` from q0 (nq,) on encoded goals; q0 is not changed.

    Raises:
        InputError: `inverse` with a non-square system.
    """
    if plan.method == "inverse" and row_count(goal_int) != plan.free:
        raise InputError(f"method 'inverse' needs a square system: {row_count(goal_int)} goal "
                         f"rows vs {plan.free} free DOFs; use 'pinv' or 'dls'")
    if plan.free == 0:  # nothing can move: the start is the answer
        start = perf_counter()
        errors = goal_errors(model, q0, goal_int, goal_flt)
        success = within_tolerance(errors, goal_flt, plan.options)
        return Result(q0.copy(), success, "converged" if success else "local_minimum", 0,
                      max(float(errors[:, 0].max()), 0.0), max(float(errors[:, 1].max()), 0.0),
                      np.zeros((0, 3)), plan.method, 0, perf_counter() - start, False,
                      errors)
    return run_packed(plan, q0, goal_int, goal_flt)


def run_packed(plan: Plan, q0: np.ndarray, goal_int: np.ndarray,
               goal_flt: np.ndarray) -> BufferResult:
    """The compiled loop of `plan` from q0 (nq,), without `solve_planned`'s checks.

    For a plan that is `Plan.fast`, or one whose checks have passed.
    """
    nq, ng = len(q0), len(goal_int)
    out = np.empty(single.out_size(nq, ng))
    return BufferResult(single.solve_packed(q0, *plan.packed, goal_int, goal_flt, out), out, nq,
                        ng, plan.method)
