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

from typing import TYPE_CHECKING

import numpy as np

from ..kernels.goals import goal_jacobian, goal_rows
from ..model import Model
from .attempts import STEP, Driver, State, evaluate, run_attempts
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
        qs, vs = self.model.arrays.scalar_q, self.model.arrays.scalar_v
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
        arrays = model.arrays
        goal_jacobian(state.world, arrays.joint_int, arrays.col_int, arrays.col_mult,
                      state.col_axis, state.col_point, self.goal_int, self.goal_flt, self.rows,
                      self.jac, self.scratch, self.scratch2)
        grad = -(self.jac.T @ state.residual)
        dq = self._tangent(y)
        for v in arrays.quat_v:
            grad[v:v + 3] = _right_jacobian(dq[v:v + 3]).T @ grad[v:v + 3]
        return state.cost, grad[self.free] * self.factor


class _Monitor:
    """The L-BFGS-B callback: reports each iteration to the attempt driver, stops when told."""

    def __init__(self, problem: _Problem, driver: Driver, options: Options):
        self.problem, self.driver, self.options = problem, driver, options
        self.answer, self.kept = STEP, None
        self.history: list[np.ndarray] = []

    def __call__(self, intermediate_result: OptimizeResult) -> None:
        """Record one iteration; raise StopIteration when the driver ends the attempt."""
        state = self.problem.state(intermediate_result.x)
        self.history.append(state.history_row())
        self.answer, keep = self.driver.stepped(state.cost, state.within(self.options))
        if keep:
            self.kept = state
        if self.answer != STEP:
            raise StopIteration


def _attempt(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, options: Options,
             scale: np.ndarray, state: State, driver: Driver
             ) -> tuple[int, State | None, list[np.ndarray]]:
    """One L-BFGS-B run from `state` (an `AttemptFunction`)."""
    from scipy.optimize import Bounds, minimize  # loaded by `solve_lbfgsb`

    problem = _Problem(model, goal_int, goal_flt, state.q, scale)
    monitor = _Monitor(problem, driver, options)
    if not problem.free.size:
        return driver.gave_up(), None, []
    lo, hi = problem.bounds()
    minimize(problem.cost_and_gradient, np.zeros(problem.free.size), jac=True,
             method="L-BFGS-B", bounds=Bounds(lo, hi), callback=monitor,
             options={"maxiter": options.max_attempt_iterations, "ftol": 0.0,
                      "gtol": 1e-14})
    if monitor.answer == STEP:  # L-BFGS-B ended the search itself (no way down it sees)
        monitor.answer = driver.gave_up()
    return monitor.answer, monitor.kept, monitor.history


def load_optimizer() -> None:
    """Import SciPy's optimizer: 0.3-1 s the first time in a process, nothing after.

    `iksolve.Solver` calls it when made for lbfgsb (or with it as the fallback), so that no
    solve pays it; `solve_lbfgsb` calls it before its time limit's clock starts.
    """
    import scipy.optimize  # noqa: F401


def solve_lbfgsb(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                 options: Options, scale: np.ndarray) -> Result:
    """Minimise ``0.5 |e|^2`` with scipy's L-BFGS-B, limits as hard bounds (module docstring).

    Each attempt runs up to `max_iterations` L-BFGS-B iterations and stops early within
    tolerance, after `stall_iterations` iterations without `min_progress`, or at the time
    limit; failed attempts restart as the attempt driver draws them (frozen DOFs kept).
    Works for every goal kind and joint type (custom joints too); needs scipy. The first
    call in a process loads SciPy's optimizer (`load_optimizer`) before the time limit's
    clock starts, and `run_attempts` the compiled code, so the limit bounds the solve from
    the first call on.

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
    load_optimizer()

    def attempt(state: State, driver: Driver) -> tuple[int, State | None, list[np.ndarray]]:
        return _attempt(model, goal_int, goal_flt, options, scale, state, driver)

    return run_attempts(model, goal_int, goal_flt, q0, options, scale, "lbfgsb", attempt)
