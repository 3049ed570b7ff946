"""Cyclic coordinate descent (CCD), and the plumbing the Python solver families share.

One CCD iteration is one sweep over the DOFs that move the goal effectors, from the deepest
joint toward the root. Each DOF takes its optimal value with every other DOF held fixed:

- a rotation DOF (a hinge, or one Euler angle of a `Ball`, about its current world axis)
  turns by the closed-form angle that best brings the effector points (and, for orientation
  goals, the effector frame axes) toward their targets, projected on the plane normal to the
  axis (``atan2``), then the best angle within the limits is taken;
- a translation DOF moves by the weighted mean projection of the position errors on its axis;
- a quaternion joint (`Spherical`, `Free`) turns by the best-fit rotation (a weighted Kabsch
  fit, the shortest arc for a single point) applied with `Model.integrate`, so it stays unit.

A DOF update that would raise the cost ``0.5*|e|^2`` is undone, so the cost never increases
(orientation targets and mimic followers make the closed-form step approximate). Position
pairs are weighted ``weight^2`` (exact for the position residual); each of the three frame
axes of an orientation goal ``weight^2 / 2`` (their squared distance is ~2 angle^2).

The sweeps and the attempt loop run compiled (`iksolve.kernels.ccd`); the restarts and the
answer are made here. The shared pieces (`evaluate`, `iterate`, `run_attempts`, `finish`,
joint `Unit` steps, in Python) are also used by `fabrik`, `analytic` and `quasi_newton`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..goals import ORIENTATION, POSE, POSITION
from ..joints import QUATERNION, TRANSLATION
from ..kernels import ccd as kernel_ccd
from ..kernels.ccd import best_rotation, nearest_angle
from ..kernels.goals import evaluate_goals, goal_rows
from ..kernels.rotation import rotvec_from_matrix
from ..kernels.single import HISTORY_CAP
from ..model import Model, restart_stream
from .jacobian import within_tolerance
from .options import Options
from .result import STATUSES, Result

_TWO_PI = 2.0 * np.pi


# ----------------------------------------------------------------- shared plumbing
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
    a_done, b_done = a.within(options), b.within(options)
    return a_done > b_done or (a_done == b_done and a.cost < b.cost)


@dataclass
class Attempt:
    """The outcome of one attempt (a start configuration and its iterations).

    Attributes:
        state: the best state the attempt reached.
        status: one of `STATUSES`, for that state.
        iterations: iterations taken.
        history: (k, 3) rows of `State.history_row`, the start included.
    """

    state: State
    status: str
    iterations: int
    history: list[np.ndarray]


def iterate(state: State, options: Options, deadline: float,
            step: Callable[[State, float], State]) -> Attempt:
    """Apply `step` until tolerance, no progress, `max_iterations` or the deadline.

    A step that lowers the best cost by at most ``min_progress`` (relative) counts as a stall;
    `stall_iterations` stalls in a row stop the attempt as a local minimum. The best state
    seen is kept (for steps that may raise the cost).

    Args:
        state: the start.
        options: tolerances, `max_iterations`, `min_progress`, `stall_iterations`.
        deadline: `time.perf_counter` value after which no step starts.
        step: one iteration of a method, ``step(state, deadline)``; it stops its inner
            updates once the deadline passes, so time limits hold to about one update.
    """
    best = state
    history = [state.history_row()]
    status, stall, iterations = "max_iterations", 0, 0
    for _ in range(options.max_iterations):
        if state.within(options):
            break
        if time.perf_counter() > deadline:
            status = "time_limit"
            break
        state = step(state, deadline)
        iterations += 1
        history.append(state.history_row())
        progress = best.cost - state.cost
        stall = stall + 1 if progress <= options.min_progress * best.cost else 0
        if better(state, best, options):
            best = state
        if stall >= options.stall_iterations:
            status = "local_minimum"
            break
    if best.within(options):
        status = "converged"
    return Attempt(best, status, iterations, history)


def restart_configuration(model: Model, q0: np.ndarray, scale: np.ndarray,
                          rng: np.random.Generator) -> np.ndarray:
    """A random in-limit q (nq,) with the frozen (scale 0) coordinates of `q0` kept."""
    q = model.random_configuration(rng)
    for qi, v in zip(model._scalar_q, model._scalar_v, strict=True):
        if scale[v] == 0.0:
            q[qi] = q0[qi]
    for qi, v in zip(model._quat_q, model._quat_v, strict=True):
        if not np.any(scale[v:v + 3]):
            q[qi:qi + 4] = q0[qi:qi + 4]
    return model.clamp(q)


def run_attempts(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                 options: Options, scale: np.ndarray, method: str,
                 attempt: Callable[[np.ndarray, float], Attempt],
                 start: float | None = None) -> Result:
    """Run `attempt` from q0, then from seeded random restarts, and keep the best answer.

    Stops at the first attempt within tolerance, after ``options.restarts`` restarts, or at
    the time limit (then the status is "time_limit" unless an answer was found).

    Args:
        model: the figure.
        goal_int: (ng, 3) encoded goals.
        goal_flt: (ng, GOAL_FLOATS) their floats.
        q0: (nq,) first start, within limits.
        options: `restarts`, `seed`, `time_limit` and the tolerances.
        scale: (nv,) column scale; DOFs with scale 0 keep their q0 values in restarts.
        method: the method name the `Result` carries.
        attempt: ``attempt(q_start, deadline) -> Attempt``.
        start: `time.perf_counter` value the time limit counts from (default: now), so a
            method's set-up before the attempts counts against it.
    """
    start = time.perf_counter() if start is None else start
    deadline = start + (np.inf if options.time_limit is None else options.time_limit)
    rng = restart_stream(options.seed)
    best: Attempt | None = None
    history: list[np.ndarray] = []
    iterations = used = 0
    out_of_time = False
    for k in range(options.restarts + 1):
        used = k
        q_start = q0 if k == 0 else restart_configuration(model, q0, scale, rng)
        result = attempt(q_start, deadline)
        iterations += result.iterations
        history += result.history
        if best is None or better(result.state, best.state, options):
            best = result
        if result.status == "converged":
            break
        if result.status == "time_limit" or time.perf_counter() > deadline:
            out_of_time = True
            break
    assert best is not None
    status = "time_limit" if out_of_time and best.status != "converged" else best.status
    return finish(model, goal_int, goal_flt, best.state.q, options, method, status, iterations,
                  history, used, time.perf_counter() - start)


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
    if success:
        status = "converged"
    elif status == "converged":
        status = "local_minimum"
    return Result(q=q, success=success, status=status, iterations=iterations,
                  position_error=max(float(state.errors[:, 0].max()), 0.0),
                  angle_error=max(float(state.errors[:, 1].max()), 0.0),
                  history=np.array(history).reshape(-1, 3), method=method, restarts=restarts,
                  time=elapsed, goal_errors=state.errors)


def world_points(state: State, goal_int: np.ndarray, goal_flt: np.ndarray) -> np.ndarray:
    """(ng, 3) world position of each goal's effector point."""
    frames = goal_int[:, 1]
    local = goal_flt[:, 0:3, None]
    return (state.world[frames, :3, :3] @ local)[:, :, 0] + state.world[frames, :3, 3]


def goal_moves(model: Model, goal_int: np.ndarray) -> np.ndarray:
    """(nj, ng) bool: frame j is the effector of goal g or one of its ancestors."""
    out = np.zeros((len(model.nodes), goal_int.shape[0]), dtype=bool)
    for g, frame in enumerate(goal_int[:, 1]):
        out[model.ancestors(int(frame)), g] = True
    return out


def require(model: Model, goal_int: np.ndarray, kinds: tuple[int, ...], method: str,
            names: str) -> None:
    """InputError unless every goal kind is in `kinds` and the model has no custom joint."""
    if model.has_custom:
        raise InputError(f"method {method!r}: models with custom joints are not supported; "
                         "use method='lbfgsb'")
    bad = [int(g) for g in range(goal_int.shape[0]) if goal_int[g, 0] not in kinds]
    if bad:
        raise InputError(f"method {method!r} supports {names} goals only; goal(s) {bad} are "
                         "of another kind (use 'lbfgsb' or a Jacobian method)")


# ----------------------------------------------------------------- joint units
@dataclass(frozen=True)
class Unit:
    """DOFs moved together by a coordinate step: one scalar DOF, or a quaternion's three.

    Attributes:
        kind: ROTATION, TRANSLATION or QUATERNION.
        node: the frame whose joint owns the DOFs.
        column: the (first) Jacobian column of the DOFs.
        coord: the q index of the scalar, or of the quaternion's w.
        dofs: tangent indices, (1,) or (3,).
    """

    kind: int
    node: int
    column: int
    coord: int
    dofs: np.ndarray


def joint_units(model: Model, node: int, scale: np.ndarray) -> list[Unit]:
    """The movable (scale > 0) units of a frame's joint, in product (outer to inner) order.

    Mimic followers own no DOFs and give no units.
    """
    joint_int, prim_int = model._joint_int, model._prim_int
    units = []
    for p in range(joint_int[node, 1], joint_int[node, 2]):
        kind, coord, column = int(prim_int[p, 0]), int(prim_int[p, 1]), int(prim_int[p, 2])
        dof = int(model._col_int[column, 1])
        if model._dof_owner[dof] != node:
            continue
        end = dof + (3 if kind == QUATERNION else 1)
        if scale[dof:end].max() > 0.0:
            units.append(Unit(kind, node, column, coord, np.arange(dof, end)))
    return units


def in_limit_angle(current: float, wanted: float, lower: float, upper: float) -> float | None:
    """The representative ``wanted + 2*pi*k`` within the limits nearest `current`, or None."""
    k0 = round((current - wanted) / _TWO_PI)
    inside = [c for c in (wanted + _TWO_PI * (k0 + k) for k in (0, -1, 1)) if lower <= c <= upper]
    return min(inside, key=lambda c: abs(c - current)) if inside else None


def correlation(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``sum w a b^T`` (3, 3) of vector pairs: all a rotation fit needs to know of them.

    Args:
        a: (k, 3) vectors as they are.
        b: (k, 3) the same vectors as wanted.
        w: (k,) weights.
    """
    return a.T @ (w[:, None] * b)


def hinge_angle(axis: np.ndarray, corr: np.ndarray) -> float:
    """Angle [rad] about the unit `axis` (3,) that best turns vectors `a` onto `b`.

    Maximises ``sum w * b . R(angle) a`` in closed form (both projected on the plane normal
    to the axis): ``angle = atan2(sum w axis.(a x b), sum w a_p.b_p)``, from the pairs'
    `correlation` (3, 3).
    """
    cross = np.array([corr[1, 2] - corr[2, 1], corr[2, 0] - corr[0, 2],
                      corr[0, 1] - corr[1, 0]])
    cosine = np.trace(corr) - axis @ corr @ axis
    return float(np.arctan2(axis @ cross, cosine))


def turn_quaternion(model: Model, state: State, unit: Unit, rotation: np.ndarray,
                    scale: np.ndarray) -> np.ndarray:
    """New q (nq,) with a quaternion unit turned by the world `rotation` (3, 3) about its pivot.

    The world rotation vector becomes a body-frame tangent step (frozen components dropped)
    applied with `Model.integrate`, so the quaternion stays unit.
    """
    body = state.col_axis[unit.column:unit.column + 3] @ rotvec_from_matrix(rotation)
    dq = np.zeros(model.dof_count)
    dq[unit.dofs] = np.where(scale[unit.dofs] > 0.0, body, 0.0)
    return model.integrate(state.q, dq)


def rotate_unit(model: Model, state: State, unit: Unit, corr: np.ndarray,
                scale: np.ndarray) -> np.ndarray:
    """New q (nq,) after the best step of a rotation or quaternion unit for vector pairs.

    Args:
        model: the figure.
        state: the current state.
        unit: a ROTATION or QUATERNION unit.
        corr: (3, 3) `correlation` of the pairs: vectors from the unit's pivot (the joint
            origin) as they are, and as wanted.
        scale: (nv,) column scale (frozen quaternion components do not move).
    """
    if unit.kind == QUATERNION:
        return turn_quaternion(model, state, unit, best_rotation(corr), scale)
    q = state.q.copy()
    turn = hinge_angle(state.col_axis[unit.column], corr)
    c = unit.coord
    q[c] = nearest_angle(q[c], q[c] + turn, model.lower[c], model.upper[c])
    return q


def translate_unit(model: Model, state: State, unit: Unit, d: np.ndarray,
                   w: np.ndarray) -> np.ndarray:
    """New q (nq,) after the best step of a translation unit toward displacements `d` (k, 3).

    The step is the weighted mean projection of `d` on the world axis, clipped to the limits.
    """
    q = state.q.copy()
    step = float(w @ (d @ state.col_axis[unit.column])) / float(w.sum())
    c = unit.coord
    q[c] = np.clip(q[c] + step, model.lower[c], model.upper[c])
    return q


# ----------------------------------------------------------------- CCD
class _Sweep:
    """CCD sweeps for fixed goals: the units in sweep order, each with the goals it moves.

    The attempts run compiled (`iksolve.kernels.ccd.ccd_attempt`, the rules of `iterate`):
    in Python a Panda pose sweep cost about 0.5 ms, nearly all of it the small array
    operations of each unit, and the bookkeeping around each sweep about 20 us more.
    """

    def __init__(self, model: Model, goal_int: np.ndarray, goal_flt: np.ndarray,
                 scale: np.ndarray):
        self.model, self.goal_int, self.goal_flt = model, goal_int, goal_flt
        moves = goal_moves(model, goal_int)
        kinds = goal_int[:, 0]
        position = (kinds == POSITION) | (kinds == POSE)
        orientation = (kinds == ORIENTATION) | (kinds == POSE)
        steps, step_moves = [], []
        for node in reversed(range(len(model.nodes))):
            pos = (moves[node] & position).any()
            rot = (moves[node] & orientation).any()
            for unit in reversed(joint_units(model, node, scale)):
                if pos or (rot and unit.kind != TRANSLATION):
                    steps.append((unit.kind, unit.column, unit.coord, int(unit.dofs[0])))
                    step_moves.append(moves[node])
        # the kernels' `problem`: the model, the goals and the steps
        self.problem = (model._joint_int, model._origin, model._prim_int, model._prim_flt,
                        model._scalar_q, model._scalar_v, model._quat_q, model._quat_v,
                        model.lower, model.upper, scale, goal_int, goal_flt,
                        goal_rows(goal_int), np.array(steps, dtype=np.int64).reshape(-1, 4),
                        np.array(step_moves, dtype=np.int64).reshape(-1, goal_int.shape[0]))

    def attempt(self, q_start: np.ndarray, options: Options, deadline: float) -> Attempt:
        """Sweeps from `q_start` under the rules of `iterate`; none starts after `deadline`.

        `deadline` is a `time.perf_counter` value.
        """
        state = evaluate(self.model, q_start, self.goal_int, self.goal_flt)
        arrays = (state.q.copy(), state.world, state.col_axis, state.col_point,
                  state.residual, state.errors)
        history = np.empty((min(options.max_iterations + 1, HISTORY_CAP), 3))
        code, iterations, cost = kernel_ccd.ccd_attempt(
            arrays, self.problem, deadline - time.perf_counter(), options.tolerance,
            options.angle_tolerance, options.max_iterations, options.min_progress,
            options.stall_iterations, history)
        return Attempt(State(*arrays, cost, self.goal_flt), STATUSES[code], iterations,
                       list(history[:iterations + 1]))


def solve_ccd(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
              options: Options, scale: np.ndarray) -> Result:
    """Cyclic coordinate descent for Position, Orientation and Pose goals on any tree.

    One iteration is one sweep over the DOFs that move the goal effectors, deepest first
    (see the module docstring); the cost never increases. Stops within tolerance, after
    `stall_iterations` sweeps without progress ("local_minimum"), at `max_iterations` or the
    time limit; then restarts from seeded random configurations (frozen DOFs kept at q0).
    CCD converges linearly: give it more `max_iterations` than the Jacobian methods.
    Non-zero column scales (stiffness) do not change the steps; DOFs with scale 0 never move.

    Args:
        model: the figure (no custom joints).
        goal_int: (ng, 3) encoded goals (`iksolve.goals.encode_goals`).
        goal_flt: (ng, GOAL_FLOATS) their floats.
        q0: (nq,) start, within limits.
        options: solve options.
        scale: (nv,) column scale, 0 for frozen DOFs.

    Returns:
        The best `Result` over the attempts, ``method="ccd"``.

    Raises:
        InputError: Aim or Distance goals, or a model with custom joints.
    """
    start = time.perf_counter()
    require(model, goal_int, (POSITION, ORIENTATION, POSE), "ccd",
            "Position, Orientation and Pose")
    sweep = _Sweep(model, goal_int, goal_flt, scale)

    def attempt(q_start: np.ndarray, deadline: float) -> Attempt:
        return sweep.attempt(q_start, options, deadline)

    return run_attempts(model, goal_int, goal_flt, q0, options, scale, "ccd", attempt, start)
