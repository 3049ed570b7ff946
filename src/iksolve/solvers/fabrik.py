"""FABRIK (Aristidou & Lasenby 2011) on joint positions, mapped back to joint values.

The points are the world origins of the joints that can bend (those with a free rotational
DOF that move a goal effector) and one point per goal (its effector point). Each bone joins a
point to its nearest bending ancestor; bone lengths are taken from the current pose. One
iteration:

1. backward: every goal point is put on its target; moving toward the root, each bending
   point is placed at its bone length from each child, on the line to the child, and a
   sub-base with several children takes the average of their proposals;
2. forward: the topmost bending points go back to where they are (they cannot move), then
   each point is placed at its bone length from its parent, on the line to it;
3. mapping to joint values, parent first, with forward kinematics recomputed after each
   joint: joint j turns so that its subtree, as it is now, best matches the FABRIK points:
   the vectors from j to each point below it should equal the FABRIK vectors from j's FABRIK
   point, in a weighted best fit where j's child bones weigh 1 and the points further down
   1e-3 (they only choose what the bones leave free: the twist about a single bone, which
   sets the plane a hinge below j bends in). A `Ball` (all 3 DOFs free) or quaternion joint
   takes that rotation at once (Euler decomposition, or a tangent step); a hinge (or a partly
   frozen ball) takes, DOF by DOF, the closed-form best angle about its world axis. Limits
   clamp every value.

The returned q is the truth: errors and success are measured by forward kinematics at q,
never on the FABRIK points. Translational DOFs (a `Free` root, a `Prismatic`) are not FABRIK
points: after the mapping each one, parent first, takes its exact least-squares step toward
the goals it moves (the weighted mean error along its axis). Position goals only.
"""

from __future__ import annotations

import time

import numpy as np

from ..goals import POSITION
from ..joints import TRANSLATION
from ..kernels.layout import G_TARGET, G_WEIGHT
from ..kernels.rotation import best_rotation
from ..model import Model
from .analytic import has_full_rotation, turn_joint
from .attempts import State, evaluate, require, run_attempts, stepwise
from .options import Options
from .result import Result
from .units import (
    correlation,
    goal_moves,
    joint_units,
    rotate_unit,
    translate_unit,
    world_points,
)

_SHORT = 1e-12  # bones shorter than this (or points closer) have no direction
# Weight of the points below a joint's direct children in its best fit (children weigh 1):
# small, so they only choose what the bones leave free (the twist about a single bone).
_DEEPER_WEIGHT = 1e-3


class _Points:
    """The FABRIK point tree of a model and goals, and one FABRIK iteration on it.

    Points 0..nb-1 are the bending joints (frames, parents first), then one point per goal.
    """

    def __init__(self, model: Model, goal_int: np.ndarray, goal_flt: np.ndarray,
                 scale: np.ndarray):
        self.model, self.goal_int, self.goal_flt, self.scale = model, goal_int, goal_flt, scale
        moves = goal_moves(model, goal_int)
        self.joints = [j for j in range(len(model.nodes)) if moves[j].any() and any(
            u.kind != TRANSLATION for u in joint_units(model, j, scale))]
        # per bending joint: None where it turns at once (has_full_rotation), else its
        # rotation units, innermost first
        self.turns = [None if has_full_rotation(model, j, scale) else
                      [u for u in reversed(joint_units(model, j, scale)) if u.kind != TRANSLATION]
                      for j in self.joints]
        self.slides = [(u, np.flatnonzero(moves[j])) for j in range(len(model.nodes))
                       for u in joint_units(model, j, scale) if u.kind == TRANSLATION
                       and moves[j].any()]
        self.weight_sq = goal_flt[:, G_WEIGHT] ** 2
        point_of = {j: k for k, j in enumerate(self.joints)}
        nb = len(self.joints)
        self.parent = np.full(nb + goal_int.shape[0], -1)
        for k, j in enumerate(self.joints):
            self.parent[k] = self._bending_ancestor(model.nodes[j].parent, point_of)
        for g, frame in enumerate(goal_int[:, 1]):
            self.parent[nb + g] = self._bending_ancestor(int(frame), point_of)
        self.children = [np.flatnonzero(self.parent == k) for k in range(len(self.parent))]
        self.below = [self._subtree(k) for k in range(nb)]
        self.targets = goal_flt[:, G_TARGET:G_TARGET + 3]

    def _bending_ancestor(self, frame: int, point_of: dict[int, int]) -> int:
        """The point of the nearest bending joint at or above `frame`, -1 if none."""
        while frame >= 0 and frame not in point_of:
            frame = self.model.nodes[frame].parent
        return point_of.get(frame, -1)

    def _subtree(self, k: int) -> np.ndarray:
        """Indices of every point below point k."""
        out, todo = [], list(self.children[k])
        while todo:
            c = todo.pop()
            out.append(c)
            todo += list(self.children[c])
        return np.array(sorted(out), dtype=np.int64)

    def positions(self, state: State) -> np.ndarray:
        """(n_points, 3) world positions: joint origins, then goal effector points."""
        return np.concatenate([state.world[self.joints, :3, 3],
                               world_points(state, self.goal_int, self.goal_flt)])

    def solve_points(self, x: np.ndarray) -> np.ndarray:
        """One backward and forward FABRIK pass from positions `x` (n, 3); new positions."""
        parent = self.parent
        has_parent = parent >= 0
        length = np.zeros(len(parent))
        length[has_parent] = np.linalg.norm(x[has_parent] - x[parent[has_parent]], axis=1)
        nb = len(self.joints)
        p = x.copy()
        p[nb:] = self.targets
        for k in reversed(range(nb)):
            kids = self.children[k]
            if parent[k] >= 0 and kids.size:
                p[k] = np.mean([_toward(p[c], x[k], length[c]) for c in kids], axis=0)
        for k in range(len(parent)):
            if parent[k] < 0:
                p[k] = x[k]
            else:
                p[k] = _toward(p[parent[k]], p[k], length[k])
        return p

    def __call__(self, state: State, deadline: float = np.inf) -> State:
        """One FABRIK iteration: points, then joint values parent-first (module docstring).

        Past `deadline` the remaining joints keep their values (the time limit holds).
        """
        p = self.solve_points(self.positions(state))
        for k in range(len(self.joints)):
            if time.perf_counter() > deadline:
                return state
            below = self.below[k]
            if below.size:
                w = np.where(self.parent[below] == k, 1.0, _DEEPER_WEIGHT)
                q = self._fit(state, k, p[below] - p[k], w)
                state = evaluate(self.model, q, self.goal_int, self.goal_flt)
        for unit, goals in self.slides:
            d = self.targets[goals] - world_points(state, self.goal_int[goals],
                                                   self.goal_flt[goals])
            q = translate_unit(self.model, state, unit, d, self.weight_sq[goals])
            state = evaluate(self.model, q, self.goal_int, self.goal_flt)
        return state

    def _vectors(self, state: State, k: int) -> np.ndarray:
        """(n, 3) vectors from bending point k to each point below it, at `state`."""
        x = self.positions(state)
        return x[self.below[k]] - x[k]

    def _fit(self, state: State, k: int, wanted: np.ndarray, w: np.ndarray) -> np.ndarray:
        """New q with bending joint k turned to best map its vectors onto `wanted` (n, 3)."""
        units = self.turns[k]
        if units is None:
            turn = best_rotation(correlation(self._vectors(state, k), wanted, w))
            return turn_joint(self.model, state, self.joints[k], turn, self.scale)
        q = state.q
        for unit in units:
            if q is not state.q:
                state = evaluate(self.model, q, self.goal_int, self.goal_flt)
            corr = correlation(self._vectors(state, k), wanted, w)
            q = rotate_unit(self.model, state, unit, corr, self.scale)
        return q


def _toward(anchor: np.ndarray, point: np.ndarray, length: float) -> np.ndarray:
    """The point at `length` from `anchor` on the line toward `point` (anchor if undefined)."""
    d = point - anchor
    norm = float(np.linalg.norm(d))
    if norm <= _SHORT:
        return anchor.copy()
    return anchor + d * (length / norm)


def solve_fabrik(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                 options: Options, scale: np.ndarray) -> Result:
    """FABRIK for Position goals on chains and trees with several effectors.

    See the module docstring for the point model and the mapping back to joint values.
    Stops within tolerance (measured at q), after `stall_iterations` iterations without
    progress ("local_minimum"), at `max_iterations` or the time limit; then restarts as
    the attempt driver draws them (frozen DOFs kept at q0). The best q seen is returned.

    Args:
        model: the figure (no custom joints).
        goal_int: (ng, 3) encoded Position goals (`iksolve.goals.encode_goals`).
        goal_flt: (ng, GOAL_FLOATS) their floats.
        q0: (nq,) start, within limits.
        options: solve options.
        scale: (nv,) column scale, 0 for frozen DOFs (never moved).

    Returns:
        The best `Result` over the attempts, ``method="fabrik"``.

    Raises:
        InputError: goals other than Position, or a model with custom joints.
    """
    require(model, goal_int, (POSITION,), "fabrik", "Position")
    points = _Points(model, goal_int, goal_flt, scale)
    return run_attempts(model, goal_int, goal_flt, q0, options, scale, "fabrik",
                        stepwise(points, options))
