"""`solve_nonlinear`: the IK step rules as a generic least-squares solver for f(x) = target.

The loop is Python (f and its Jacobian are user callables); each step is one of the compiled
step rules of `iksolve.kernels.steps`, applied to J = jacobian(x) (m, n) and the residual
e = target - f(x) (m,), and added to x. Bounds clamp x after every step; a variable sitting
on a bound whose step points outward is removed from the step (its column is zeroed and
the step recomputed once). "lm" accepts a trial point only when the cost 0.5 |e|^2
decreases, so its cost never increases; every other method takes each step it computes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..kernels import layout, steps
from ..kernels.attempts import LM_MAX_DAMPING_SQ, STEP, lm_damping
from ..kernels.layout import STATUSES
from .attempts import Driver

__all__ = ["METHODS", "STATUSES", "NonlinearResult", "solve_nonlinear"]

METHODS = ("inverse", "pinv", "transpose", "dls", "sdls", "lm", "cg")
_UNUSED_FLOATS = {name: 0.0 for name, _ in layout.FLOAT_PARAMS}
_UNUSED_INTS = {name: 0 for name, _ in layout.INT_PARAMS}
_SDLS_GAMMA = np.pi / 4

_UserFunction = Callable[[np.ndarray], object]


@dataclass
class NonlinearResult:
    """The answer of one `solve_nonlinear` call.

    Attributes:
        x: (n,) the best point reached (the lowest cost), within the bounds and finite.
        success: True exactly when ``|f(x) - target|_inf <= tolerance`` at `x`.
        status: "converged", "local_minimum", "max_iterations" or "time_limit".
        iterations: trial points evaluated (for "lm", rejected trials included).
        residual: ``|f(x) - target|_inf`` at `x`.
        history: (iterations + 1,) cost 0.5 |f - target|^2 at the start and after each step.
        method: the method that produced `x`.
    """

    x: np.ndarray
    success: bool
    status: str
    iterations: int
    residual: float
    history: np.ndarray
    method: str


@dataclass(frozen=True)
class _Settings:
    """The checked scalar arguments of `solve_nonlinear` (see there)."""

    method: str
    tolerance: float
    max_iterations: int
    max_step: float | None
    damping: float
    time_limit: float | None
    min_progress: float
    stall_iterations: int
    pinv_cut: float
    cg_iterations: int | None


@dataclass(frozen=True)
class _Problem:
    """The user's system with checked shapes: f (m,), jacobian (m, n), bounds (n,)."""

    f: _UserFunction
    jacobian: _UserFunction
    target: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    def residual(self, x: np.ndarray) -> np.ndarray:
        """(m,) target - f(x); InputError when f returns the wrong shape or non-finite values."""
        return self.target - _evaluate(self.f, x, "f", self.target.shape)

    def jac(self, x: np.ndarray) -> np.ndarray:
        """(m, n) jacobian(x), C-contiguous float64; InputError when it is malformed."""
        return _evaluate(self.jacobian, x, "jacobian", (self.target.shape[0], x.shape[0]))


# ------------------------------------------------------------------------ checks at the door
def _number(name: str, value: object, minimum: float, allow_equal: bool = True,
            finite: bool = True) -> float:
    """`value` as a float >= minimum (> minimum when not allow_equal); InputError otherwise."""
    if isinstance(value, bool):
        raise InputError(f"{name} must be a number, got {value!r}")
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    too_small = number < minimum or (number == minimum and not allow_equal)
    if np.isnan(number) or (finite and not np.isfinite(number)) or too_small:
        relation = ">=" if allow_equal else ">"
        kind = "finite and " if finite else ""
        raise InputError(f"{name} must be {kind}{relation} {minimum:g}, got {value!r}")
    return number


def _integer(name: str, value: object, minimum: int) -> int:
    """`value` as an int >= minimum; InputError otherwise (bools are not integers)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _settings(method: object, tolerance: object, max_iterations: object, max_step: object,
              damping: object, time_limit: object, min_progress: object,
              stall_iterations: object, pinv_cut: object,
              cg_iterations: object) -> _Settings:
    """Check the scalar arguments of `solve_nonlinear`; InputError naming the first bad one."""
    if not isinstance(method, str) or method not in METHODS:
        raise InputError(f"unknown method {method!r}; choose one of {METHODS}")
    cut = _number("pinv_cut", pinv_cut, 0.0)
    if cut >= 1.0:
        raise InputError(f"pinv_cut must be < 1, got {pinv_cut!r}")
    return _Settings(
        method=method,
        tolerance=_number("tolerance", tolerance, 0.0),
        max_iterations=_integer("max_iterations", max_iterations, 1),
        max_step=None if max_step is None else _number("max_step", max_step, 0.0, False),
        damping=_number("damping", damping, 0.0),
        time_limit=None if time_limit is None else _number("time_limit", time_limit, 0.0,
                                                           finite=False),
        min_progress=_number("min_progress", min_progress, 0.0),
        stall_iterations=_integer("stall_iterations", stall_iterations, 1),
        pinv_cut=cut,
        cg_iterations=None if cg_iterations is None else _integer("cg_iterations",
                                                                  cg_iterations, 1),
    )


def _vector(name: str, value: object, size: int | None, allow_infinite: bool = False
            ) -> np.ndarray:
    """`value` as a new float (size,) array (any size >= 1 when None); InputError otherwise."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a 1-D array of numbers, got {value!r}") from None
    expected = "(n,) with n >= 1" if size is None else f"({size},)"
    if arr.ndim != 1 or arr.shape[0] == 0 or (size is not None and arr.shape[0] != size):
        raise InputError(f"{name} must have shape {expected}, got shape {arr.shape}")
    bad = np.isnan(arr) if allow_infinite else ~np.isfinite(arr)
    if np.any(bad):
        what = "NaN" if allow_infinite else "NaN or inf"
        raise InputError(f"{name} contains {what} at index {int(np.flatnonzero(bad)[0])}")
    return arr


def _bounds(lower: object, upper: object, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(n,) lower and upper bounds, -inf / +inf where not given; InputError when malformed."""
    lo = np.full(n, -np.inf) if lower is None else _vector("lower", lower, n, True)
    hi = np.full(n, np.inf) if upper is None else _vector("upper", upper, n, True)
    if np.any(lo == np.inf):
        raise InputError("lower must not contain +inf")
    if np.any(hi == -np.inf):
        raise InputError("upper must not contain -inf")
    if np.any(lo > hi):
        index = int(np.flatnonzero(lo > hi)[0])
        raise InputError(f"lower must be <= upper, but lower[{index}] = {lo[index]!r} > "
                         f"upper[{index}] = {hi[index]!r}")
    return lo, hi


def _evaluate(fn: _UserFunction, x: np.ndarray, name: str, shape: tuple[int, ...] | None
              ) -> np.ndarray:
    """fn(x) as a C-contiguous float64 array of `shape` (None: any (m,), m >= 1).

    Raises:
        InputError: the value is not numeric, has another shape, or holds NaN / inf.
    """
    value = fn(x.copy())
    try:
        out = np.ascontiguousarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}(x) returned {type(value).__name__}, not an array of "
                         "numbers") from None
    if shape is None and (out.ndim != 1 or out.shape[0] == 0):
        raise InputError(f"{name}(x) returned shape {out.shape}, expected (m,) with m >= 1")
    if shape is not None and out.shape != shape:
        raise InputError(f"{name}(x) returned shape {out.shape}, expected {shape}")
    if not np.all(np.isfinite(out)):
        raise InputError(f"{name}(x) returned NaN or inf at x = {x.tolist()}")
    return out


def _problem(f: _UserFunction, jacobian: _UserFunction, x: np.ndarray, target: object,
             lower: np.ndarray, upper: np.ndarray) -> tuple[_Problem, np.ndarray]:
    """The checked system and its residual (m,) at x; f is called once to learn m."""
    for name, fn in (("f", f), ("jacobian", jacobian)):
        if not callable(fn):
            raise InputError(f"{name} must be callable, got {type(fn).__name__}")
    value = _evaluate(f, x, "f", None)
    goal = np.zeros(value.shape[0]) if target is None else _vector("target", target,
                                                                   value.shape[0])
    return _Problem(f, jacobian, goal, lower, upper), goal - value


# ------------------------------------------------------------------------------- the step
def _method_step(settings: _Settings, jac: np.ndarray, e: np.ndarray,
                 damping_sq: float) -> np.ndarray:
    """(n,) the compiled step of `settings.method` for J (m, n) and residual e (m,)."""
    method = settings.method
    if method == "inverse":
        return steps.inverse_step(jac, e)[0]
    if method == "pinv":
        return steps.svd_solve(jac, e, settings.pinv_cut)
    if method == "transpose":
        return steps.transpose_step(jac, e)
    if method == "sdls":
        blocks = np.arange(jac.shape[0] + 1, dtype=np.int64)
        gamma = _SDLS_GAMMA if settings.max_step is None else settings.max_step
        return steps.sdls_step(jac, e, blocks, gamma)
    if method == "cg":
        return steps.cg_step(jac, e, settings.cg_iterations or jac.shape[1])
    return steps.damped_step(jac, e, damping_sq)


def _step(settings: _Settings, problem: _Problem, x: np.ndarray, e: np.ndarray,
          damping_sq: float) -> np.ndarray:
    """(n,) the step from x: bound-blocked variables removed, then clamped to max_step."""
    jac = problem.jac(x)
    dx = _method_step(settings, jac, e, damping_sq)
    outward = ((x <= problem.lower) & (dx < 0.0)) | ((x >= problem.upper) & (dx > 0.0))
    if np.any(outward):
        jac[:, outward] = 0.0
        dx = _method_step(settings, jac, e, damping_sq)
        dx[outward] = 0.0
    if settings.max_step is not None:
        peak = float(np.max(np.abs(dx)))
        if peak > settings.max_step:
            dx *= settings.max_step / peak
    return dx


# ------------------------------------------------------------------------------- the loop
def _parameters(settings: _Settings) -> tuple[np.ndarray, np.ndarray]:
    """The attempt driver's parameters for one attempt of `settings` (the rest unused)."""
    limit = np.inf if settings.time_limit is None else settings.time_limit
    fparams = layout.pack(layout.FLOAT_PARAMS, {"time_limit": limit,
                                                "min_progress": settings.min_progress},
                          _UNUSED_FLOATS)
    iparams = layout.pack(layout.INT_PARAMS, {
        "method": layout.METHOD_CODES[settings.method],
        "max_iterations": settings.max_iterations,
        "max_attempt_iterations": settings.max_iterations, "restarts": 0,
        "stall_iterations": settings.stall_iterations, "plateau_steps": 0}, _UNUSED_INTS)
    return fparams, iparams.astype(np.int64)


def _iterate(settings: _Settings, problem: _Problem, x: np.ndarray,
             e: np.ndarray) -> NonlinearResult:
    """Step from x (with residual e) until the attempt driver stops; its best point."""
    driver = Driver(*_parameters(settings))
    cost = 0.5 * float(e @ e)
    damping_sq = settings.damping ** 2
    history = [cost]
    best = x, e
    answer, _ = driver.started(cost, bool(np.max(np.abs(e)) <= settings.tolerance))
    while answer == STEP:
        dx = _step(settings, problem, x, e, damping_sq)
        if not np.any(dx) or not np.all(np.isfinite(dx)):  # a zero or unusable step
            answer = driver.gave_up()
            break
        trial = np.clip(x + dx, problem.lower, problem.upper)
        trial_e = problem.residual(trial)
        trial_cost = 0.5 * float(trial_e @ trial_e)
        accept, stuck = True, False
        if settings.method == "lm":
            accept, damping_sq = lm_damping(damping_sq, cost, trial_cost)
            stuck = damping_sq > LM_MAX_DAMPING_SQ
        if accept:
            x, e, cost = trial, trial_e, trial_cost
        history.append(cost)
        answer, keep = driver.stepped(cost, bool(np.max(np.abs(e)) <= settings.tolerance),
                                      accept, False, stuck)
        if keep:
            best = x, e
    x, e = best
    status, success = driver.outcome()
    return NonlinearResult(x=x, success=success, status=status, iterations=len(history) - 1,
                           residual=float(np.max(np.abs(e))), history=np.array(history),
                           method=settings.method)


def solve_nonlinear(
    f: _UserFunction,
    jacobian: _UserFunction,
    x0: np.ndarray | list[float],
    target: np.ndarray | list[float] | None = None,
    method: str = "lm",
    lower: np.ndarray | list[float] | None = None,
    upper: np.ndarray | list[float] | None = None,
    tolerance: float = 1e-10,
    max_iterations: int = 100,
    max_step: float | None = None,
    damping: float = 1e-3,
    time_limit: float | None = None,
    min_progress: float = 1e-12,
    stall_iterations: int = 5,
    pinv_cut: float = 1e-4,
    cg_iterations: int | None = None,
) -> NonlinearResult:
    """Solve f(x) = target in the least-squares sense with one of the IK step rules.

    Each iteration takes J = jacobian(x) and e = target - f(x), computes the method's step
    dx with J dx ~ e, clamps it and moves to clip(x + dx, lower, upper).

    Args:
        f: x (n,) -> (m,) residual function.
        jacobian: x (n,) -> (m, n), the derivative of f.
        x0: (n,) start; a start outside the bounds is clamped to them. Not modified.
        target: (m,) right-hand side; None: zeros.
        method: "inverse" (J^-1 e, square systems only; the pseudo-inverse at a singular
            J), "pinv" (pseudo-inverse, singular values below pinv_cut * s_max ignored),
            "transpose" (alpha J^T e with the optimal alpha), "dls" (damped least squares
            with the fixed `damping`), "sdls" (selectively damped, each row its own block,
            largest change max_step, or pi/4 when max_step is None), "lm"
            (Levenberg-Marquardt: damped least squares whose damping adapts; a trial is
            accepted only when the cost decreases, then damping^2 /= 3, else
            damping^2 *= 4) or "cg" (CGLS on the normal equations).
        lower: (n,) lower bounds (entries may be -inf); None: unbounded below.
        upper: (n,) upper bounds (entries may be +inf); None: unbounded above.
        tolerance: converged when ``|f(x) - target|_inf <= tolerance``.
        max_iterations: the most trial points to evaluate.
        max_step: largest ``|dx_i|`` per step (dx is scaled down as a whole); None: no clamp.
        damping: lambda of "dls", and the starting lambda of "lm".
        time_limit: wall-time budget [s] (time.perf_counter), checked before each step;
            None: unlimited.
        min_progress: a relative cost decrease ``(c - c_new) / c`` at or below this counts
            as no progress.
        stall_iterations: steps without progress in a row before stopping at
            "local_minimum" (the rules of the attempt driver, `iksolve.kernels.attempts`).
            A rejected "lm" trial does not count: it raises the damping, and "lm" stops
            there once damping^2 exceeds 1e10.
        pinv_cut: relative singular-value cut of "pinv", in [0, 1).
        cg_iterations: CG iterations per step of "cg"; None: n.

    Returns:
        A `NonlinearResult`; `x` is finite and within the bounds, `success` is checked at
        `x`, and the status is "converged", "local_minimum" (no progress, a zero step, or
        lm's damping too large), "max_iterations" or "time_limit".

    Raises:
        InputError: a bad x0, target, lower, upper, method or numeric option; f or jacobian
            not callable; "inverse" on a non-square system; f(x) or jacobian(x) returning
            the wrong shape or NaN / inf (at x0 or at any later point). The message names
            the argument.
    """
    settings = _settings(method, tolerance, max_iterations, max_step, damping, time_limit,
                         min_progress, stall_iterations, pinv_cut, cg_iterations)
    x = _vector("x0", x0, None)
    lo, hi = _bounds(lower, upper, x.shape[0])
    x = np.clip(x, lo, hi)
    problem, e = _problem(f, jacobian, x, target, lo, hi)
    if settings.method == "inverse" and e.shape[0] != x.shape[0]:
        raise InputError(f"method 'inverse' needs a square system: f has {e.shape[0]} rows "
                         f"vs {x.shape[0]} unknowns; use 'pinv', 'dls' or 'lm'")
    return _iterate(settings, problem, x, e)
