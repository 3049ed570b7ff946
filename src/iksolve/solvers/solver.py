"""`Solver`: the plan of a method on a model, made once; `solve` and `solve_batch` over it.

A `Solver` checks its method and options, works out which DOFs move and how their columns
are scaled, and (for the compiled methods) packs the kernel's plan with the model's restart
table, once. ``solver.solve(goals)`` then only encodes the goals and runs. `solve` and
`solve_batch` are thin wrappers that remember one solver per model, method and plain
options, so repeated calls skip the set-up too.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Iterable, Sequence
from time import perf_counter

import numpy as np

from ..camera import Camera
from ..errors import IKWarning, InputError
from ..goals import POSE, POSITION, Goal, encode_goals
from ..kernels import attempts as kernel_attempts
from ..kernels.layout import G_FRAME, G_TARGET, G_TOLERANCE, STATUSES
from ..model import Model
from ..shapes import Shape
from .analytic import solve_analytic
from .batch import BatchResult, run_batch
from .ccd import solve_ccd
from .collision import collision_tables, least_distance
from .fabrik import solve_fabrik
from .jacobian import METHODS as JACOBIAN_METHODS
from .jacobian import (
    Plan,
    check_compiled,
    goal_errors,
    make_plan,
    run_packed,
    solve_planned,
    within_tolerance,
)
from .memo import last_solver, memo_of
from .options import Options, stiffness_of
from .quasi_newton import load_optimizer, solve_lbfgsb
from .result import Result

_FAMILIES = {"ccd": solve_ccd, "fabrik": solve_fabrik, "analytic": solve_analytic,
             "lbfgsb": solve_lbfgsb}
METHOD_NAMES = (*JACOBIAN_METHODS, *_FAMILIES)
_STEP_OPTIONS = ("max_step", "target_clamp", "rest_weight")  # the compiled loop's alone


class Solver:
    """One method with its options on one model: the plan, made once and visible.

    ``Solver(model, "lm", tolerance=1e-5).solve(goals, q0)`` gives exactly what
    ``iksolve.solve(model, goals, q0, "lm", tolerance=1e-5)`` gives. A solver never changes
    after it is made and solving changes neither it nor the model, so one solver may serve
    many threads at once.

    Args:
        model: the figure.
        method: one of `METHOD_NAMES`.
        active: optional (nv,) bool mask of DOFs the solves may move.
        frozen: frame names whose joints stay fixed (one name may be given alone).
        base: only DOFs between `base` and each goal's effector move (a chain per goal).
        separate: with `base`, solve each goal alone on its own chain, in the order given,
            each from the previous answer (`time_limit` bounds them all); errors, success
            and status are measured on all goals together at the final q.
        **options: see `Options`.

    Attributes:
        model: the figure.
        method: the method's name.
        options: the checked `Options`, per-method defaults filled in.
        scale: (nv,) column scale of each DOF, 1/stiffness where it may move and 0 where
            not; None with `base` (the chains depend on the goals' effectors).
        plan: the compiled methods' `Plan` (kernel arrays, restart table, parameters); None
            for the other families and with `base`.

    Raises:
        InputError: unknown method, bad option, mask or frame name; a compiled method on a
            model with custom joints.
    """

    def __init__(self, model: Model, method: str = "dls", *, active: np.ndarray | None = None,
                 frozen: str | Iterable[str] = (), base: str | None = None,
                 separate: bool = False, **options: object) -> None:
        if not isinstance(model, Model):
            raise InputError(f"model must be an iksolve Model, got {type(model).__name__}")
        if method not in METHOD_NAMES:
            raise InputError(f"unknown method {method!r}; choose one of {METHOD_NAMES}")
        if method not in JACOBIAN_METHODS:
            for name in _STEP_OPTIONS:
                if name in options:
                    raise InputError(f"method {method!r} does not take {name}= (it shapes the "
                                     "Jacobian methods' steps: "
                                     f"{', '.join(JACOBIAN_METHODS)}); leave it out")
        opts = Options.from_kwargs(options, method)
        if opts.fallback is not None and opts.fallback not in METHOD_NAMES:
            raise InputError(f"unknown fallback {opts.fallback!r}; choose one of {METHOD_NAMES}")
        if opts.obstacles or opts.self_collision:
            for role, name in (("method", method), ("fallback", opts.fallback)):
                if name is not None and name not in JACOBIAN_METHODS:
                    raise InputError(f"{role} {name!r} does not check collisions; obstacles= "
                                     f"and self_collision= need a Jacobian method: "
                                     f"{', '.join(JACOBIAN_METHODS)}")
        if separate and base is None:
            raise InputError("separate=True needs base= (the root frame of every chain)")
        if base is not None:
            model.frame_index(base, "base")
        self.model, self.method, self.options = model, method, opts
        self._active = None if active is None else _mask(model, active)
        self._frozen = _names(frozen)
        self._base, self._separate = base, separate
        self._stiffness = stiffness_of(model, opts.stiffness)
        self.scale = None if base is not None else _scale(model, self._active, self._frozen,
                                                           None, (), self._stiffness)
        self.plan: Plan | None = None
        if method in JACOBIAN_METHODS and self.scale is not None:
            self.plan = make_plan(model, method, opts, self.scale)  # (checks custom joints)
        elif method in JACOBIAN_METHODS:  # chains: the plans are made per goal set
            check_compiled(model, method)
        if "lbfgsb" in (method, opts.fallback):
            load_optimizer()  # SciPy, once per process: outside every solve's time limit
        # `plan` runs as it is: no fallback, no camera, no chains
        self._direct = self.plan is not None and self.plan.direct
        # one goal may go straight to the kernel: `_direct`, and `Plan.fast`
        self._fast = self._direct and self.plan is not None and self.plan.fast

    def __repr__(self) -> str:
        return f"Solver({self.model.name!r}, method={self.method!r})"

    def solve(self, goals: Goal | Sequence[Goal],
              q0: Sequence[float] | np.ndarray | None = None) -> Result:
        """Find joint values that reach the goals; see `iksolve.solve`.

        Args:
            goals: one goal or a list of goals (stacked into one system).
            q0: (nq,) start; None starts from the rest pose. A q0 outside the limits is
                clamped to them with an `IKWarning`.

        Returns:
            A `Result`; `q` is always within limits and `success` is re-checked at `q`.
        """
        model = self.model
        if type(goals) is list and len(goals) == 1 and isinstance(goals[0], Goal):
            goals = goals[0]  # the same system as the goal alone
        if self._fast and isinstance(goals, Goal):  # straight to the kernel
            encoded = goals._encoded  # (`Goal.kernel_arrays` inline when known: 0.3 us less)
            goal_int = (encoded[1] if encoded is not None and encoded[0] is model
                        else goals.kernel_arrays(model)[0])
            start = model._rest_start if q0 is None else model.clamp_start(q0, "q0")
            return run_packed(self.plan, start, goal_int, goals._rows)  # type: ignore[arg-type]
        goal_int, goal_flt = encode_goals(model, goals)
        if self._direct:  # (the rest pose is read, not copied)
            start = model._rest_start if q0 is None else model.clamp_start(q0, "q0")
            return solve_planned(model, goal_int, goal_flt, start, self.plan)  # type: ignore[arg-type]
        start = model.rest_pose() if q0 is None else model.clamp_start(q0, "q0")
        opts = self.options
        if opts.camera is not None:
            goal_flt = goal_flt.copy()  # (a single goal's arrays are shared)
            _screen_tolerances(goal_int, goal_flt, opts.camera, opts.pixel_tolerance)
        if self._separate:
            return self._solve_chains(goal_int, goal_flt, start)
        return self._with_fallback(goal_int, goal_flt, start, self._scale_for(goal_int), opts)

    def solve_batch(self, effector: str, targets: np.ndarray, q0: np.ndarray | None = None,
                    trajectory: bool = False, point: Sequence[float] | None = None
                    ) -> BatchResult:
        """Solve one effector for many targets; see `iksolve.solve_batch`.

        Raises:
            InputError: not a compiled method, a solver with `base`, bad targets or q0.
        """
        if self.method not in JACOBIAN_METHODS:
            raise InputError(f"solve_batch method must be one of {tuple(JACOBIAN_METHODS)}, "
                             f"got {self.method!r}")
        if self.plan is None:
            raise InputError("solve_batch: base= chains are not supported; use active= or "
                             "frozen=")
        return run_batch(self.model, self.plan, effector, targets, q0, trajectory, point)

    # ----------------------------------------------------------------- the general path
    def _scale_for(self, goal_int: np.ndarray) -> np.ndarray:
        """(nv,) column scale for goals on these effectors (the chains with `base`)."""
        if self.scale is not None:
            return self.scale
        return _scale(self.model, self._active, self._frozen, self._base,
                      [int(f) for f in goal_int[:, G_FRAME]], self._stiffness)

    def _run(self, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray, method: str,
             opts: Options, scale: np.ndarray) -> Result:
        """One method on encoded goals; the solver's own plan when it applies."""
        if method in _FAMILIES:
            return _FAMILIES[method](self.model, goal_int, goal_flt, q0, opts, scale)
        plan = self.plan
        if plan is None or method != self.method or scale is not self.scale:
            plan = make_plan(self.model, method, opts, scale)
        return solve_planned(self.model, goal_int, goal_flt, q0, plan)

    def _with_fallback(self, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                       scale: np.ndarray, opts: Options) -> Result:
        """The method; if it fails and a fallback is set, that from the first one's best q."""
        result = self._run(goal_int, goal_flt, q0, self.method, opts, scale)
        if result.success or opts.fallback is None or result.status == "time_limit":
            return result
        rest = opts
        if opts.time_limit is not None:
            rest = dataclasses.replace(opts, time_limit=max(opts.time_limit - result.time, 0.0))
        second = self._run(goal_int, goal_flt, result.q, opts.fallback, rest, scale)
        second.iterations += result.iterations
        second.time += result.time
        second.history = np.concatenate([result.history, second.history])
        # (the errors stand for the cost: the two methods may scale their columns differently)
        return second if kernel_attempts.better(
            second.success, second.min_distance >= opts.margin,
            second.position_error + second.angle_error, result.success,
            result.min_distance >= opts.margin,
            result.position_error + result.angle_error) else result

    def _solve_chains(self, goal_int: np.ndarray, goal_flt: np.ndarray,
                      q0: np.ndarray) -> Result:
        """Each goal on its own chain base -> effector, one after another; errors over all.

        The time limit bounds the whole call: each chain gets what the ones before it left,
        and once it is spent the remaining goals are not tried.
        """
        model, opts = self.model, self.options
        start = perf_counter()
        scales = [self._scale_for(goal_int[g:g + 1]) for g in range(goal_int.shape[0])]
        _warn_of_shared_joints(model, scales)
        q = q0
        iterations, histories, last = 0, [], None
        for g in range(goal_int.shape[0]):
            chain_opts = opts
            if opts.time_limit is not None:
                left = max(opts.time_limit - (perf_counter() - start), 0.0)
                chain_opts = dataclasses.replace(opts, time_limit=left)
            last = self._with_fallback(goal_int[g:g + 1], goal_flt[g:g + 1], q, scales[g],
                                       chain_opts)
            q, iterations = last.q, iterations + last.iterations
            histories.append(last.history)
            if last.status == "time_limit":
                break
        errors = goal_errors(model, q, goal_int, goal_flt)
        tables, _ = collision_tables(model, opts.obstacles, opts.self_collision,
                                     np.max(scales, axis=0))
        least = least_distance(model, q, tables)
        success = within_tolerance(errors, goal_flt, opts) and least >= opts.margin
        status = STATUSES[kernel_attempts.final_status(STATUSES.index(last.status), success)]
        return Result(q=q, success=success, status=status, iterations=iterations,
                      position_error=float(max(errors[:, 0].max(), 0.0)),
                      angle_error=float(max(errors[:, 1].max(), 0.0)),
                      history=np.concatenate(histories), method=self.method,
                      time=perf_counter() - start, goal_errors=errors, min_distance=least)


def _warn_of_shared_joints(model: Model, scales: list[np.ndarray]) -> None:
    """An IKWarning naming the joints on more than one chain (later chains may undo earlier)."""
    chains = np.array([scale > 0.0 for scale in scales])
    shared = np.flatnonzero(chains.sum(axis=0) > 1)
    if shared.size:
        joints = dict.fromkeys(model.joint_names[j] for j in model._dof_owner[shared])
        warnings.warn(f"separate=True: the chains share the joints {', '.join(joints)}; a "
                      "later goal's chain may undo an earlier one's answer (solve them "
                      "together, or choose another base)", IKWarning, stacklevel=4)


def _names(frozen: str | Iterable[str]) -> tuple[str, ...]:
    """The `frozen` argument as a tuple of frame names (one name given alone is one name)."""
    return (frozen,) if isinstance(frozen, str) else tuple(frozen)


def _mask(model: Model, active: np.ndarray) -> np.ndarray:
    """The `active` option as an (nv,) bool array; InputError for another shape."""
    arr = np.array(active, dtype=bool)  # (a copy: the caller's array may change later)
    if arr.shape != (model.dof_count,):
        raise InputError(f"active must have shape ({model.dof_count},), got {arr.shape}")
    return arr


def _scale(model: Model, active: np.ndarray | None, frozen: Iterable[str], base: str | None,
           goals_frames: Sequence[int], stiffness: np.ndarray | None = None) -> np.ndarray:
    """(nv,) column scale: 1/stiffness for DOFs the solve may move, 0 for the others.

    `stiffness` (nv,) defaults to the model's own.
    """
    stiffness = model.stiffness if stiffness is None else stiffness
    if active is None and base is None and not frozen:
        return 1.0 / stiffness
    mask = np.ones(model.dof_count, dtype=bool)
    if active is not None:
        mask &= active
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
            goal_flt[g, G_TOLERANCE] = camera.world_tolerance(goal_flt[g, G_TARGET:G_TARGET + 3],
                                                             pixels)


# ----------------------------------------------------------------- the function wrappers
_PLAIN_VALUES = (int, float, str, bool, type(None))
_SOLVERS_KEPT = 64  # remembered solvers per model


def solver_for(model: Model, method: str, options: dict[str, object],
               active: np.ndarray | None = None, frozen: str | Iterable[str] = (),
               base: str | None = None, separate: bool = False) -> Solver:
    """A `Solver` for these arguments: a remembered one when every value is plain.

    Plain: numbers, strings, None, frame names in `frozen`, a bool `active` mask
    (remembered by its bytes) and obstacles given as a list or tuple of shapes (values).
    """
    frozen = _names(frozen)
    obstacles = options.get("obstacles")
    if type(obstacles) in (list, tuple) and all(isinstance(s, Shape) for s in obstacles):
        options = {**options, "obstacles": tuple(obstacles)}
    plain = all(type(value) in _PLAIN_VALUES or (name == "obstacles" and type(value) is tuple)
                for name, value in options.items()) and all(
        type(name) is str for name in frozen)
    mask = None
    if active is not None:
        active = _mask(model, active)
        mask = active.tobytes()
    if not plain:
        return Solver(model, method, active=active, frozen=frozen, base=base,
                      separate=separate, **options)
    key = (method, mask, frozen, base, separate,
           *[(name, type(value), value) for name, value in options.items()])
    solvers = memo_of(model).solvers
    solver = solvers.get(key)
    if solver is None:
        solver = Solver(model, method, active=active, frozen=frozen, base=base,
                        separate=separate, **options)
        if len(solvers) >= _SOLVERS_KEPT:
            solvers.clear()
        solvers[key] = solver
    if active is None and not frozen and base is None and not separate:
        memo_of(model).last[method] = (
            dict(options), {name: type(value) for name, value in options.items()}, solver)
    return solver  # type: ignore[return-value]


def solve(
    model: Model,
    goals: Goal | Sequence[Goal],
    q0: Sequence[float] | np.ndarray | None = None,
    method: str = "dls",
    active: np.ndarray | None = None,
    frozen: str | Iterable[str] = (),
    base: str | None = None,
    separate: bool = False,
    **options: object,
) -> Result:
    """Find joint values that reach the goals: ``Solver(model, method, ...).solve(goals, q0)``.

    Args:
        model: the figure.
        goals: one goal or a list of goals (stacked into one system).
        q0: (nq,) start; None starts from the rest pose (the same goals give the same answer).
            A q0 outside the limits is clamped to them with an `IKWarning`.
        method: one of `METHOD_NAMES`.
        active: optional (nv,) bool mask of DOFs the solve may move.
        frozen: frame names whose joints stay fixed (one name may be given alone).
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
    solver = None
    if active is None and base is None and not frozen and not separate:
        solver = last_solver(model, method, options)
    if solver is None:
        solver = solver_for(model, method, options, active, frozen, base, separate)
    return solver.solve(goals, q0)  # type: ignore[union-attr]


def solve_batch(
    model: Model,
    effector: str,
    targets: np.ndarray,
    q0: np.ndarray | None = None,
    method: str = "dls",
    trajectory: bool = False,
    point: Sequence[float] | None = None,
    **options: object,
) -> BatchResult:
    """Solve one effector for many targets: in parallel on all cores, or along a trajectory.

    ``Solver(model, method, **options).solve_batch(effector, targets, q0, trajectory,
    point)``.

    Args:
        model: the figure (no custom joints).
        effector: the frame that should reach each target.
        targets: (N, 3) world points (position goals) or (N, 4, 4) world poses (pose goals).
        q0: None (every target starts from the rest pose), one (nq,) start for all, or
            (N, nq) starts, one per target (warm starts). Clamped to the limits (IKWarning).
        method: a Jacobian method (dls, lm, pinv, cg, sdls, transpose, inverse).
        trajectory: solve targets in order, each from the previous answer (q0 starts the
            first); one core.
        point: (3,) point on the effector (its local frame), default its origin.
        **options: as for `iksolve.solve` (tolerance, restarts, seed, time_limit per target...).

    Returns:
        A `BatchResult` with one row per target.

    Raises:
        InputError: bad targets, q0, method, effector or option.
    """
    if not isinstance(model, Model):
        raise InputError(f"model must be an iksolve Model, got {type(model).__name__}")
    if method not in JACOBIAN_METHODS:
        raise InputError(f"solve_batch method must be one of {tuple(JACOBIAN_METHODS)}, "
                         f"got {method!r}")
    if model.has_custom:
        raise InputError("solve_batch: models with custom joints are not compiled")
    return solver_for(model, method, options).solve_batch(effector, targets, q0, trajectory,
                                                          point)
