"""The attempts of the solver families whose steps run in Python: the driver's Python side.

`run_attempts` runs a family's attempts under the compiled attempt driver
(`iksolve.kernels.attempts`, the rules every family follows): the first from q0, the
restarts from `restart_start` (the stored configurations nearest the goals first, as the
compiled loop draws them), keeping the best state the driver names, and builds the `Result`.
A family supplies an attempt: steps from a start until the driver says RESTART or STOP
(`stepwise` makes one from a single step). `Driver` is the driver for loops written in
Python (FABRIK, L-BFGS-B's callback, `iksolve.solve_nonlinear`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..kernels import attempts as kernel_attempts
from ..kernels.attempts import RESTART, STEP, STOP
from ..kernels.goals import evaluate_goals, goal_rows
from ..kernels.layout import (
    F_SEED_TURN,
    F_TIME,
    G_KIND,
    I_SEED,
    LOCAL_MINIMUM,
    STATUSES,
)
from ..model import Model
from .jacobian import within_tolerance
from .memo import restart_table
from .options import Options, kernel_parameters
from .result import Result

__all__ = ["RESTART", "STEP", "STOP", "Driver", "State", "better", "evaluate", "finish",
           "require", "run_attempts", "stepwise"]


@dataclass(frozen=True)
class State:
    """Kinematics and goal residuals at one configuration.

    Attributes:
        q: (nq,) configuration.
        world: (nj, 4, 4) world transform of every frame.
        col_axis: (nc, 3) world axis of every Jacobian column.
        col_point: (nc, 3) a world point on each rotation column's axis (the joint origin).
        residual: (m,) weighted goal residuals ``weight * (g - f(q))``.
        errors: (ng, 2) position [units] and angle [rad] error per goal, -1 where n/a.
        cost: ``0.5 * |residual|^2``.
        goal_flt: (ng, GOAL_FLOATS) the encoded goals (for their own tolerances).
    """

    q: np.ndarray
    world: np.ndarray
    col_axis: np.ndarray
    col_point: np.ndarray
    residual: np.ndarray
    errors: np.ndarray
    cost: float
    goal_flt: np.ndarray

    def within(self, options: Options) -> bool:
        """True when every goal error is within tolerance (a goal's own, else the solve's)."""
        return within_tolerance(self.errors, self.goal_flt, options)

    def history_row(self) -> np.ndarray:
        """(3,) cost, largest position error, largest angle error."""
        return np.array([self.cost, max(float(self.errors[:, 0].max()), 0.0),
                         max(float(self.errors[:, 1].max()), 0.0)])


def evaluate(model: Model, q: np.ndarray, goal_int: np.ndarray, goal_flt: np.ndarray,
             columns: bool = True) -> State:
    """FK, column geometry and goal residuals at a configuration; custom joints work too.

    Args:
        model: the figure.
        q: (nq,) configuration.
        goal_int: (ng, 3) encoded goals.
        goal_flt: (ng, GOAL_FLOATS) their floats.
        columns: also compute custom joints' column derivatives (needed for their Jacobian).
    """
    world, col_axis, col_point = model._kinematics(q, columns=columns)
    rows = goal_rows(goal_int)
    residual = np.empty(rows[-1])
    errors = np.empty((goal_int.shape[0], 2))
    evaluate_goals(world, goal_int, goal_flt, rows, residual, errors)
    return State(q, world, col_axis, col_point, residual, errors, 0.5 * float(residual @ residual),
                 goal_flt)


def better(a: State, b: State, options: Options) -> bool:
    """True when `a` beats `b`: within tolerance where `b` is not, else a lower cost."""
    return kernel_attempts.better(a.within(options), True, a.cost, b.within(options), True,
                                  b.cost)


class Driver:
    """The compiled attempt driver for a loop written in Python: one solve's memory.

    Args:
        fparams, iparams: the solve's parameters (`iksolve.solvers.options.kernel_parameters`).

    Attributes:
        state: the driver's memory (`iksolve.kernels.layout.DriverState`).
        deadline: `time.perf_counter` value after which no step should start (inf: none).
    """

    def __init__(self, fparams: np.ndarray, iparams: np.ndarray) -> None:
        self.fparams, self.iparams = fparams, iparams
        self.state = kernel_attempts.begin()
        self.deadline = time.perf_counter() + fparams[F_TIME]

    def started(self, cost: float, done: bool) -> tuple[int, bool]:
        """An attempt's start was evaluated: the driver's answer, and whether to keep it."""
        self.state, answer, keep = kernel_attempts.started(self.state, self.fparams,
                                                           self.iparams, cost, done, True)
        return answer, keep

    def stepped(self, cost: float, done: bool, accepted: bool = True, pushing: bool = False,
                stuck: bool = False) -> tuple[int, bool]:
        """A step was taken (see `iksolve.kernels.attempts.stepped`): answer, and keep?"""
        self.state, answer, keep = kernel_attempts.stepped(
            self.state, self.fparams, self.iparams, cost, done, True, accepted, pushing,
            stuck)
        return answer, keep

    def gave_up(self) -> int:
        """End the attempt at a local minimum without a step: the family can make none.

        (Its step was zero or not finite, or its own search, L-BFGS-B's, ended.) Returns
        the driver's next answer.
        """
        self.state, answer = kernel_attempts.end_attempt(self.state, self.fparams,
                                                         self.iparams, LOCAL_MINIMUM)
        return answer

    def outcome(self) -> tuple[str, bool]:
        """The solve's status and whether its best state is within tolerance."""
        status, success = kernel_attempts.outcome(self.state)
        return STATUSES[status], bool(success)


# ``attempt(start, driver) -> (answer, kept, history)``: steps from `start` (a State the
# driver has seen) until the driver answers RESTART or STOP; `kept` is the last state the
# driver said to keep (None: none), `history` a row per step.
AttemptFunction = Callable[["State", Driver], tuple[int, "State | None", list[np.ndarray]]]


def stepwise(step: Callable[[State, float], State], options: Options) -> AttemptFunction:
    """An attempt of repeated `step` (``step(state, deadline) -> state``), every step taken."""

    def attempt(state: State, driver: Driver) -> tuple[int, State | None, list[np.ndarray]]:
        kept, rows, answer = None, [], STEP
        while answer == STEP:
            state = step(state, driver.deadline)
            rows.append(state.history_row())
            answer, keep = driver.stepped(state.cost, state.within(options))
            if keep:
                kept = state
        return answer, kept, rows

    return attempt


def run_attempts(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                 options: Options, scale: np.ndarray, method: str,
                 attempt: AttemptFunction,
                 reported: tuple[np.ndarray, np.ndarray] | None = None) -> Result:
    """Run `attempt` from q0, then from the driver's restarts, and keep the best answer.

    Args:
        model: the figure.
        goal_int: (ng, GOAL_INTS) encoded goals.
        goal_flt: (ng, GOAL_FLOATS) their floats.
        q0: (nq,) first start, within limits.
        options: the solve's options.
        scale: (nv,) column scale; DOFs with scale 0 keep their q0 values in restarts.
        method: the method name the `Result` carries.
        attempt: the family's attempt (`AttemptFunction`).
        reported: the goals the `Result` measures its errors on, when the attempts descend
            a reweighted copy of them (same tolerances); None: `goal_int`, `goal_flt`.
    """
    if options.time_limit is not None and method not in _loaded:
        _load(model, goal_int, goal_flt, q0, options, scale, method, attempt)
    start = time.perf_counter()
    fparams, iparams = kernel_parameters(model, options, method)
    driver = Driver(fparams, iparams)
    seed_q, seed_frames = restart_table(model, options.seed)
    seed_gap = np.zeros(0)
    arrays = model.arrays
    state = evaluate(model, q0, goal_int, goal_flt)
    history = [state.history_row()]
    answer, _ = driver.started(state.cost, state.within(options))
    best = state
    while answer != STOP:
        if answer == RESTART:
            q = np.empty(model.config_size)
            seed_gap = kernel_attempts.restart_start(
                driver.state.attempt, seed_gap, q, q0, scale, arrays.scalar_q, arrays.scalar_v,
                arrays.quat_q, arrays.quat_v, arrays.lower, arrays.upper, *model.sample_range(),
                seed_q, seed_frames, goal_int, goal_flt, fparams[F_SEED_TURN],
                iparams[I_SEED])
            state = evaluate(model, q, goal_int, goal_flt)
            history.append(state.history_row())
            answer, keep = driver.started(state.cost, state.within(options))
            kept = state if keep else None
        else:
            answer, kept, rows = attempt(state, driver)
            history += rows
        if kept is not None:
            best = kept
    status, _ = driver.outcome()
    goal_int, goal_flt = reported or (goal_int, goal_flt)
    return finish(model, goal_int, goal_flt, best.q, options, method, status,
                  driver.state.total, history, driver.state.attempt,
                  time.perf_counter() - start)


_loaded: set[str] = set()  # the families whose code this process has loaded


def _load(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
          options: Options, scale: np.ndarray, method: str, attempt: AttemptFunction) -> None:
    """Run a family once, one step and one restart, with no time limit, to load its code.

    The first call of a family in a process loads compiled code from the cache (some 5 ms
    a function, 20-70 ms in all) wherever it is first called; that is not solving, so a
    solve with a time limit does it first, before its clock starts.
    """
    _loaded.add(method)
    short = dataclasses.replace(options, time_limit=None, max_iterations=1,
                                max_attempt_iterations=1, max_total_iterations=None,
                                restarts=1)
    run_attempts(model, goal_int, goal_flt, q0, short, scale, method, attempt)


def finish(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q: np.ndarray,
           options: Options, method: str, status: str, iterations: int,
           history: list[np.ndarray], restarts: int, elapsed: float) -> Result:
    """The `Result` at `q` (clamped to the limits): success re-checked from the goal errors.

    The status is "converged" exactly when the answer is within tolerance; a "converged"
    claim that is not becomes "local_minimum".
    """
    q = model.clamp(q)
    state = evaluate(model, q, goal_int, goal_flt, columns=False)
    success = state.within(options)
    status = STATUSES[kernel_attempts.final_status(STATUSES.index(status), success)]
    return Result(q=q, success=success, status=status, iterations=iterations,
                  position_error=max(float(state.errors[:, 0].max()), 0.0),
                  angle_error=max(float(state.errors[:, 1].max()), 0.0),
                  history=np.array(history).reshape(-1, 3), method=method, restarts=restarts,
                  time=elapsed, goal_errors=state.errors)


def require(model: Model, goal_int: np.ndarray, kinds: tuple[int, ...], method: str,
            names: str) -> None:
    """InputError unless every goal kind is in `kinds` and the model has no custom joint."""
    if model.has_custom:
        raise InputError(f"method {method!r}: models with custom joints are not supported; "
                         "use method='lbfgsb'")
    bad = [int(g) for g in range(goal_int.shape[0]) if goal_int[g, G_KIND] not in kinds]
    if bad:
        raise InputError(f"method {method!r} supports {names} goals only; goal(s) {bad} are "
                         "of another kind (use 'lbfgsb' or a Jacobian method)")
