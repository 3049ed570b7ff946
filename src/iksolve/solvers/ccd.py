"""Cyclic coordinate descent (CCD).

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
axes of an orientation goal ``weight^2 / 2`` (their squared distance is ~2 angle^2). After
each sweep, Hooke & Jeeves's pattern move extrapolates the sweep's whole move when that
lowers the cost (`iksolve.kernels.ccd`).

The cost CCD descends weighs turns against offsets by the tolerances (`balanced_goals`): a
turn of one angle tolerance counts like an offset of one position tolerance, as game
engines weigh position and orientation per goal, so neither error stalls while the other
closes.

The sweeps and the attempts run compiled (`iksolve.kernels.ccd`), under the attempt driver
(`iksolve.solvers.attempts`), which also draws the restarts.
"""

from __future__ import annotations

import numpy as np

from ..goals import ORIENTATION, POSE, POSITION
from ..joints import TRANSLATION
from ..kernels import ccd as kernel_ccd
from ..kernels.goals import goal_rows
from ..kernels.layout import G_KIND, G_TOLERANCE, G_WEIGHT, I_MAX_ATTEMPT
from ..kernels.single import HISTORY_CAP
from ..model import Model
from .attempts import Driver, State, require, run_attempts
from .options import Options
from .result import Result
from .units import goal_moves, joint_units


# ----------------------------------------------------------------- CCD
class _Sweep:
    """CCD sweeps for fixed goals: the units in sweep order, each with the goals it moves.

    The attempts run compiled (`iksolve.kernels.ccd.ccd_attempt`, under the attempt driver):
    in Python a Panda pose sweep cost about 0.5 ms, nearly all of it the small array
    operations of each unit.
    """

    def __init__(self, model: Model, goal_int: np.ndarray, goal_flt: np.ndarray,
                 scale: np.ndarray):
        self.model, self.goal_int, self.goal_flt = model, goal_int, goal_flt
        moves = goal_moves(model, goal_int)
        kinds = goal_int[:, G_KIND]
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
        arrays = model.arrays
        self.problem = (arrays.joint_int, arrays.origin, arrays.prim_int, arrays.prim_flt,
                        arrays.scalar_q, arrays.scalar_v, arrays.quat_q, arrays.quat_v,
                        arrays.lower, arrays.upper, scale, goal_int, goal_flt,
                        goal_rows(goal_int), np.array(steps, dtype=np.int64).reshape(-1, 4),
                        np.array(step_moves, dtype=np.int64).reshape(-1, goal_int.shape[0]))

    def attempt(self, state: State, driver: Driver) -> tuple[int, State | None,
                                                             list[np.ndarray]]:
        """Sweeps from `state` until the driver says stop (an `AttemptFunction`), compiled."""
        arrays = (state.q.copy(), state.world.copy(), state.col_axis.copy(),
                  state.col_point.copy(), state.residual.copy(), state.errors.copy())
        best = tuple(np.empty_like(a) for a in arrays)
        history = np.empty((min(int(driver.iparams[I_MAX_ATTEMPT]), HISTORY_CAP), 3))
        driver.state, answer, rows, kept = kernel_ccd.ccd_attempt(
            arrays, self.problem, driver.state, driver.fparams, driver.iparams, history, best)
        best_state = None
        if kept:
            residual = best[4]
            best_state = State(*best, 0.5 * float(residual @ residual), self.goal_flt)
        return answer, best_state, list(history[:rows])


def balanced_goals(goal_int: np.ndarray, goal_flt: np.ndarray,
                   options: Options) -> tuple[np.ndarray, np.ndarray]:
    """The goals with every orientation part weighted by tolerance / angle tolerance.

    A pose goal becomes a position goal and an orientation goal on the same rows (so its
    two parts can be weighted apart); an orientation part's weight is multiplied by its
    goal's position tolerance (its own, else `options.tolerance`) over
    `options.angle_tolerance`. The tolerances and so success are those of the given goals.
    """
    ints, floats = [], []
    for g in range(goal_int.shape[0]):
        kind = goal_int[g, G_KIND]
        if kind == POSE or kind == POSITION:
            ints.append(goal_int[g].copy())
            ints[-1][G_KIND] = POSITION
            floats.append(goal_flt[g].copy())
        if kind == POSE or kind == ORIENTATION:
            own = goal_flt[g, G_TOLERANCE]
            ints.append(goal_int[g].copy())
            ints[-1][G_KIND] = ORIENTATION
            floats.append(goal_flt[g].copy())
            floats[-1][G_WEIGHT] *= (own if own >= 0.0 else options.tolerance) / (
                options.angle_tolerance)
    return np.array(ints), np.array(floats)


def solve_ccd(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
              options: Options, scale: np.ndarray) -> Result:
    """Cyclic coordinate descent for Position, Orientation and Pose goals on any tree.

    One iteration is one sweep over the DOFs that move the goal effectors, deepest first
    (see the module docstring); the cost never increases. Stops within tolerance, after
    `stall_iterations` sweeps without progress ("local_minimum"), at `max_iterations` or the
    time limit; then restarts as the attempt driver draws them (frozen DOFs kept at q0).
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
    require(model, goal_int, (POSITION, ORIENTATION, POSE), "ccd",
            "Position, Orientation and Pose")
    balanced_int, balanced_flt = balanced_goals(goal_int, goal_flt, options)
    sweep = _Sweep(model, balanced_int, balanced_flt, scale)
    return run_attempts(model, balanced_int, balanced_flt, q0, options, scale, "ccd",
                        sweep.attempt, reported=(goal_int, goal_flt))
