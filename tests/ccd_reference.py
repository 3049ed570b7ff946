"""The CCD sweep as it first ran, in Python: the oracle of the compiled one.

Built from the solver family's Python helpers (`rotate_unit`, `translate_unit`, ...), one
unit at a time with NumPy, as `iksolve.solvers.ccd` ran it before the sweep was compiled.
"""

import numpy as np

from iksolve.goals import ORIENTATION, POSE, POSITION
from iksolve.joints import TRANSLATION
from iksolve.kernels.ccd import PATTERN_FACTORS
from iksolve.solvers.attempts import evaluate
from iksolve.solvers.units import (
    correlation,
    goal_moves,
    joint_units,
    rotate_unit,
    translate_unit,
    world_points,
)


def reference_sweep(model, goal_int, goal_flt, scale, state):
    """One sweep from `state`: each unit's best move, deepest first, kept if the cost holds."""
    moves = goal_moves(model, goal_int)
    kinds = goal_int[:, 0]
    position = (kinds == POSITION) | (kinds == POSE)
    orientation = (kinds == ORIENTATION) | (kinds == POSE)
    weight_sq = goal_flt[:, 18] ** 2
    for node in reversed(range(len(model.nodes))):
        pos = np.flatnonzero(moves[node] & position)
        rot = np.flatnonzero(moves[node] & orientation)
        for unit in reversed(joint_units(model, node, scale)):
            if not (pos.size or (rot.size and unit.kind != TRANSLATION)):
                continue
            points = world_points(state, goal_int[pos], goal_flt[pos])
            targets = goal_flt[pos, 3:6]
            if unit.kind == TRANSLATION:
                q = translate_unit(model, state, unit, targets - points, weight_sq[pos])
            else:
                pivot = state.col_point[unit.column]
                corr = correlation(points - pivot, targets - pivot, weight_sq[pos])
                if rot.size:
                    targets_t = goal_flt[rot, 6:15].reshape(-1, 3, 3).transpose(0, 2, 1)
                    corr += np.einsum("g,gij,gjk->ik", 0.5 * weight_sq[rot],
                                      state.world[goal_int[rot, 1], :3, :3], targets_t)
                q = rotate_unit(model, state, unit, corr, scale)
            trial = evaluate(model, q, goal_int, goal_flt)
            if trial.cost <= state.cost:
                state = trial
    return state


def reference_pattern_move(model, goal_int, goal_flt, before, state):
    """Hooke & Jeeves's pattern move after a sweep from q `before` to `state`, or `state`."""
    move = model.difference(state.q, before)
    for factor in PATTERN_FACTORS:
        trial = evaluate(model, model.clamp(model.integrate(state.q, factor * move)), goal_int,
                         goal_flt)
        if trial.cost < state.cost:
            return trial
    return state
