"""L-BFGS-B on ``0.5 * |e(q)|^2`` with the joint limits as hard bounds (scipy).

The "quality over speed" method, in Python, for any model and goal kind, custom joints
included (their Jacobian columns are the model's central differences).

Variables: each attempt optimises tangent offsets ``y`` of the free DOFs (scale > 0) from
its start ``q_s``, with ``dq = scale * y`` and ``q(y) = Model.integrate(q_s, dq)``. Scalar
coordinates are ``q_s + dq``, so the limits are plain bounds on ``y``; a quaternion is
``q_s * exp(dq)``: unit by construction and unbounded. The gradient is ``-J^T e`` (J the
stacked goal Jacobian of the compiled goal kernel, e the weighted residual), taken through
the right Jacobian of the exponential map for quaternion offsets, so it is exact.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from ..kernels.goals import goal_jacobian, goal_rows
from ..model import Model
from .ccd import Attempt, State, better, evaluate, run_attempts
from .options import Options
from .result import Result

if TYPE_CHECKING:
    from scipy.optimize import OptimizeResult

_SERIES = 1e-4  # below this angle [rad] the exponential map's Jacobian uses its series


def _right_jacobian(phi: np.ndarray) -> np.ndarray:
    """Right Jacobian (3, 3) of SO(3) at the rotation vector `phi` (3,).

    ``exp(phi + d) = exp(phi) exp(J_r(phi) d)`` to first order.
    """
    theta = float(np.linalg.norm(phi))
    k = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    if theta < _SERIES:
        a, b = 0.5 - theta ** 2 / 24.0, 1.0 / 6.0 - theta ** 2 / 120.0
    else:
        a = (1.0 - np.cos(theta)) / theta ** 2
        b = (theta - np.sin(theta)) / theta ** 3
    return np.eye(3) - a * k + b * (k @ k)


class _Problem:
    """Cost, gradient and bounds of one attempt in the offset variables ``y``."""

    def __init__(self, model: Model, goal_int: np.ndarray, goal_flt: np.ndarray,
                 start: np.ndarray, scale: np.ndarray):
        self.model, self.goal_int, self.goal_flt, self.start = model, goal_int, goal_flt, start
        self.free = np.flatnonzero(scale > 0.0)
        self.factor = scale[self.free]
        self.rows = goal_rows(goal_int)
        self.jac = np.empty((self.rows[-1], model.dof_count))
        self.scratch = np.empty((6, model.dof_count))
        self.scratch2 = np.empty((6, model.dof_count))
        self.last: tuple[np.ndarray, State] | None = None

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(n_free,) lower and upper bounds of y (infinite for quaternion offsets)."""
        lo = np.full(self.model.dof_count, -np.inf)
        hi = np.full(self.model.dof_count, np.inf)
        qs, vs = self.model._scalar_q, self.model._scalar_v
        lo[vs] = self.model.lower[qs] - self.start[qs]
        hi[vs] = self.model.upper[qs] - self.start[qs]
        return lo[self.free] / self.factor, hi[self.free] / self.factor

    def _tangent(self, y: np.ndarray) -> np.ndarray:
        dq = np.zeros(self.model.dof_count)
        dq[self.free] = self.factor * y
        return dq

    def state(self, y: np.ndarray) -> State:
        """The state at offsets y (the last one computed is reused)."""
        if self.last is not None and np.array_equal(self.last[0], y):
            return self.last[1]
        state = evaluate(self.model, self.model.integrate(self.start, self._tangent(y)),
                         self.goal_int, self.goal_flt)
        self.last = (y.copy(), state)
        return state

    def cost_and_gradient(self, y: np.ndarray) -> tuple[float, np.ndarray]:
        """``0.5 |e|^2`` and its gradient (n_free,) at offsets y."""
        state = self.state(y)
        model = self.model
        goal_jacobian(state.world, model._joint_int, model._col_int, model._col_mult,
                      state.col_axis, state.col_point, self.goal_int, self.goal_flt, self.rows,
                      self.jac, self.scratch, self.scratch2)
        grad = -(self.jac.T @ state.residual)
        dq = self._tangent(y)
        for v in model._quat_v:
            grad[v:v + 3] = _right_jacobian(dq[v:v + 3]).T @ grad[v:v + 3]
        return state.cost, grad[self.free] * self.factor


class _Monitor:
    """The L-BFGS-B callback: history, best state, and the stopping rules of the package."""

    def __init__(self, problem: _Problem, start: State, options: Options, deadline: float):
        self.problem, self.options, self.deadline = problem, options, deadline
        self.best = start
        self.history = [start.history_row()]
        self.iterations, self.stall = 0, 0
        self.status: str | None = None

    def __call__(self, intermediate_result: OptimizeResult) -> None:
        """Record one iteration; raise StopIteration to stop (status set)."""
        state = self.problem.state(intermediate_result.x)
        self.iterations += 1
        self.history.append(state.history_row())
        stalled = self.best.cost - state.cost <= self.options.min_progress * self.best.cost
        self.stall = self.stall + 1 if stalled else 0
        if better(state, self.best, self.options):
            self.best = state
        if state.within(self.options):
            self.status = "converged"
        elif time.perf_counter() > self.deadline:
            self.status = "time_limit"
        elif self.stall >= self.options.stall_iterations:
            self.status = "local_minimum"
        if self.status is not None:
            raise StopIteration


def _attempt(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, start: np.ndarray,
             options: Options, scale: np.ndarray, deadline: float) -> Attempt:
    """One L-BFGS-B run from `start` (nq,)."""
    from scipy.optimize import Bounds, minimize

    problem = _Problem(model, goal_int, goal_flt, start, scale)
    first = problem.state(np.zeros(problem.free.size))
    monitor = _Monitor(problem, first, options, deadline)
    if first.within(options) or not problem.free.size:
        status = "converged" if first.within(options) else "local_minimum"
        return Attempt(first, status, 0, monitor.history)
    lo, hi = problem.bounds()
    result = minimize(problem.cost_and_gradient, np.zeros(problem.free.size), jac=True,
                      method="L-BFGS-B", bounds=Bounds(lo, hi), callback=monitor,
                      options={"maxiter": options.max_iterations, "ftol": 0.0, "gtol": 1e-14})
    final = problem.state(result.x)
    best = final if better(final, monitor.best, options) else monitor.best
    status = monitor.status or ("max_iterations" if result.status == 1 else "local_minimum")
    return Attempt(best, status, monitor.iterations, monitor.history)


def solve_lbfgsb(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                 options: Options, scale: np.ndarray) -> Result:
    """Minimise ``0.5 |e|^2`` with scipy's L-BFGS-B, limits as hard bounds (module docstring).

    Each attempt runs up to `max_iterations` L-BFGS-B iterations and stops early within
    tolerance, after `stall_iterations` iterations without `min_progress`, or at the time
    limit; failed attempts restart from seeded random configurations (frozen DOFs kept).
    Works for every goal kind and joint type (custom joints too); needs scipy.

    Args:
        model: the figure.
        goal_int: (ng, 3) encoded goals (`iksolve.goals.encode_goals`).
        goal_flt: (ng, GOAL_FLOATS) their floats.
        q0: (nq,) start, within limits.
        options: solve options.
        scale: (nv,) column scale: the offsets are ``scale * y``; 0 freezes a DOF.

    Returns:
        The best `Result` over the attempts, ``method="lbfgsb"``.
    """

    def attempt(q_start: np.ndarray, deadline: float) -> Attempt:
        return _attempt(model, goal_int, goal_flt, q_start, options, scale, deadline)

    return run_attempts(model, goal_int, goal_flt, q0, options, scale, "lbfgsb", attempt)
