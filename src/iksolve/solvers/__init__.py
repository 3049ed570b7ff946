"""`solve`: one entry point for every method; each family lives in its own module."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence

import numpy as np

from ..camera import Camera
from ..errors import InputError
from ..goals import POSE, POSITION, Goal, encode_goals
from ..model import Model
from .analytic import solve_analytic
from .ccd import solve_ccd
from .fabrik import solve_fabrik
from .jacobian import METHODS as JACOBIAN_METHODS
from .jacobian import (
    Plan,
    goal_errors,
    make_plan,
    run_packed,
    solve_jacobian,
    solve_planned,
    within_tolerance,
)
from .options import Options, stiffness_of
from .quasi_newton import solve_lbfgsb
from .result import STATUSES, Result

__all__ = ["Options", "Result", "STATUSES", "solve", "METHOD_NAMES"]

_FAMILIES = {"ccd": solve_ccd, "fabrik": solve_fabrik, "analytic": solve_analytic,
             "lbfgsb": solve_lbfgsb}
METHOD_NAMES = (*JACOBIAN_METHODS, *_FAMILIES)


def _run(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
         method: str, opts: Options, scale: np.ndarray) -> Result:
    """One method on encoded goals."""
    if method in _FAMILIES:
        return _FAMILIES[method](model, goal_int, goal_flt, q0, opts, scale)
    return solve_jacobian(model, goal_int, goal_flt, q0, method, opts, scale)


def _with_fallback(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                   method: str, opts: Options, scale: np.ndarray) -> Result:
    """Run `method`; if it fails and a fallback is set, continue from its best q with that."""
    result = _run(model, goal_int, goal_flt, q0, method, opts, scale)
    if result.success or opts.fallback is None or result.status == "time_limit":
        return result
    rest = opts
    if opts.time_limit is not None:
        rest = dataclasses.replace(opts, time_limit=max(opts.time_limit - result.time, 0.0))
    second = _run(model, goal_int, goal_flt, result.q, opts.fallback, rest, scale)
    second.iterations += result.iterations
    second.time += result.time
    second.history = np.concatenate([result.history, second.history])
    better = second.success or second.position_error + second.angle_error < (
        result.position_error + result.angle_error)
    return second if better else result


def _start(model: Model, q0: Sequence[float] | np.ndarray | None) -> np.ndarray:
    """The starting configuration: the rest pose, or q0 checked and clamped to the limits."""
    if q0 is None:
        return model.rest_pose()
    return model.clamp_start(q0, "q0")


_PLAIN_VALUES = (int, float, str, bool, type(None))
_PLAN_CACHE_SIZE = 64


def _remembered_plan(model: Model, method: str, options: dict[str, object]) -> Plan | None:
    """The plan of the last remembered set-up of `method` if the options match.

    None otherwise, or when the plan is not `Plan.fast`. Options match when their values are
    equal and of the same types (True == 1 == 1.0). This check and the short path of `solve`
    skip `_setup`, the goal encoding and `solve_planned`, with their calls and checks: about
    1 us of a 20 us Panda solve on this machine (8.7 -> 7.7 us for a solve that starts at
    its goal).
    """
    last = model._last_setups.get(method)  # (options, {name: type of its value}, set-up)
    if last is None or last[2][1] is None or not last[2][1].fast:
        return None
    try:
        if last[0] != options:
            return None
    except Exception:  # an array among the options (ambiguous truth), or a failing ==
        return None
    kinds = last[1]
    for name, value in options.items():
        if type(value) is not kinds[name]:
            return None
    return last[2][1]  # type: ignore[no-any-return]


def _setup(model: Model, method: str, options: dict[str, object]) -> tuple[Options, Plan | None]:
    """Checked options, and the compiled plan for a Jacobian method, for the default DOF mask.

    Raises InputError for an unknown method or a bad option. Remembered per model when
    every option value is a plain number, string or None (the usual case), so a repeated
    solve skips the checks. The last one used per method is also kept in
    ``model._last_setups[method]``: (options, {name: type of its value}, set-up),
    which `solve` tries first (so solves that take turns between methods keep theirs).
    """
    key = (method, *[(name, type(value), value) for name, value in options.items()])
    try:
        cached = model._plans.get(key)
    except TypeError:  # an unhashable option value (an array): never remembered
        cached = None
    if cached is not None:
        model._last_setups[method] = cached
        return cached[2]  # type: ignore[no-any-return]
    if method not in METHOD_NAMES:
        raise InputError(f"unknown method {method!r}; choose one of {METHOD_NAMES}")
    opts = Options.from_kwargs(options, method)
    if opts.fallback is not None and opts.fallback not in METHOD_NAMES:
        raise InputError(f"unknown fallback {opts.fallback!r}; choose one of {METHOD_NAMES}")
    plan = None
    if method in JACOBIAN_METHODS:
        plan = make_plan(model, method, opts, 1.0 / stiffness_of(model, opts.stiffness))
    if all(type(value) in _PLAIN_VALUES for value in options.values()):
        if len(model._plans) >= _PLAN_CACHE_SIZE:
            model._plans.clear()
        model._plans[key] = model._last_setups[method] = (
            dict(options), {name: type(value) for name, value in options.items()}, (opts, plan))
    return opts, plan


def _scale(model: Model, active: np.ndarray | None, frozen: Iterable[str],
           base: str | None, goals_frames: list[int],
           stiffness: np.ndarray | None = None) -> np.ndarray:
    """(nv,) column scale: 1/stiffness for DOFs the solve may move, 0 for frozen ones."""
    stiffness = model.stiffness if stiffness is None else stiffness
    if active is None and base is None and not frozen:
        return 1.0 / stiffness
    mask = np.ones(model.dof_count, dtype=bool)
    if active is not None:
        arr = np.asarray(active, dtype=bool)
        if arr.shape != (model.dof_count,):
            raise InputError(f"active must have shape ({model.dof_count},), got {arr.shape}")
        mask &= arr
    if base is not None:
        chains = np.zeros(model.dof_count, dtype=bool)
        for frame in goals_frames:
            chains |= model.active_dofs(tip=frame, base=base)
        mask &= chains
    mask &= model.active_dofs(frozen=frozen)
    return np.where(mask, 1.0 / stiffness, 0.0)


def _screen_tolerances(goal_int: np.ndarray, goal_flt: np.ndarray, camera: Camera,
                       pixels: float) -> None:
    """Give each position or pose goal the world tolerance of `pixels` on the camera's screen."""
    for g, kind in enumerate(goal_int[:, 0]):
        if kind in (POSITION, POSE):
            goal_flt[g, 20] = camera.world_tolerance(goal_flt[g, 3:6], pixels)


def solve(
    model: Model,
    goals: Goal | Sequence[Goal],
    q0: Sequence[float] | np.ndarray | None = None,
    method: str = "dls",
    active: np.ndarray | None = None,
    frozen: Iterable[str] = (),
    base: str | None = None,
    separate: bool = False,
    **options: object,
) -> Result:
    """Find joint values that reach the goals.

    Args:
        model: the figure.
        goals: one goal or a list of goals (stacked into one system).
        q0: (nq,) start; None starts from the rest pose (the same goals give the same answer).
            A q0 outside the limits is clamped to them with an `IKWarning`.
        method: one of `METHOD_NAMES`.
        active: optional (nv,) bool mask of DOFs the solve may move.
        frozen: frame names whose joints stay fixed.
        base: only DOFs between `base` and each goal's effector move (a chain per goal).
        separate: with `base`, solve each goal alone on its own chain, in the order given,
            each from the previous answer (fast for independent limbs); the result's errors,
            success and status are measured on all goals together at the final q.
        **options: see `Options` (tolerance, angle_tolerance, max_iterations, time_limit,
            restarts, seed, max_step, rest_weight, damping, ...).

    Returns:
        A `Result`; `q` is always within limits and `success` is re-checked at `q`.

    Raises:
        InputError: bad goals, q0, method or option (the message names it).
    """
    if not isinstance(model, Model):
        raise InputError(f"model must be an iksolve Model, got {type(model).__name__}")
    if type(goals) is list and len(goals) == 1 and isinstance(goals[0], Goal):
        goals = goals[0]  # the same system as the goal alone
    every_dof = active is None and base is None and not frozen and not separate
    if every_dof and isinstance(goals, Goal):  # a repeated solve: straight to the kernel
        fast = _remembered_plan(model, method, options)
        if fast is not None:
            encoded = goals._encoded  # (`Goal.kernel_arrays` inline when known: 0.3 us less)
            goal_int = (encoded[1] if encoded is not None and encoded[0] is model
                        else goals.kernel_arrays(model)[0])
            start = model._rest_start if q0 is None else model.clamp_start(q0, "q0")
            return run_packed(fast, start, goal_int, goals._rows)
    opts, plan = _setup(model, method, options)
    goal_int, goal_flt = encode_goals(model, goals)
    if plan is not None and plan.direct and every_dof:  # (the rest pose is read, not copied)
        start = model._rest_start if q0 is None else model.clamp_start(q0, "q0")
        return solve_planned(model, goal_int, goal_flt, start, plan)
    start = _start(model, q0)
    if opts.camera is not None:
        goal_flt = goal_flt.copy()  # (a single goal's arrays are shared)
        _screen_tolerances(goal_int, goal_flt, opts.camera, opts.pixel_tolerance)
    if separate:
        if base is None:
            raise InputError("separate=True needs base= (the root frame of every chain)")
        return _solve_chains(model, goal_int, goal_flt, start, method, opts, active, frozen,
                             base)
    scale = _scale(model, active, frozen, base, [int(f) for f in goal_int[:, 1]],
                   stiffness_of(model, opts.stiffness))
    return _with_fallback(model, goal_int, goal_flt, start, method, opts, scale)


def _solve_chains(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                  method: str, opts: Options, active: np.ndarray | None, frozen: Iterable[str],
                  base: str) -> Result:
    """Each goal on its own chain base -> effector, one after another; errors over all goals."""
    q = q0
    iterations, elapsed, histories, last = 0, 0.0, [], None
    for g in range(goal_int.shape[0]):
        scale = _scale(model, active, frozen, base, [int(goal_int[g, 1])],
                       stiffness_of(model, opts.stiffness))
        last = _with_fallback(model, goal_int[g:g + 1], goal_flt[g:g + 1], q, method, opts,
                              scale)
        q, iterations, elapsed = last.q, iterations + last.iterations, elapsed + last.time
        histories.append(last.history)
    errors = goal_errors(model, q, goal_int, goal_flt)
    success = within_tolerance(errors, goal_flt, opts)
    status = "converged" if success else ("local_minimum" if last.status == "converged"
                                          else last.status)
    return Result(q=q, success=success, status=status, iterations=iterations,
                  position_error=float(max(errors[:, 0].max(), 0.0)),
                  angle_error=float(max(errors[:, 1].max(), 0.0)),
                  history=np.concatenate(histories), method=method, time=elapsed,
                  goal_errors=errors)
