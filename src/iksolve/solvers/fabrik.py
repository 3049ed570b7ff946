"""FABRIK (Aristidou & Lasenby 2011) in joint space: both passes keep the joints' axes and limits.

The points are the pivots (world origins of the joints that bend: a free rotational DOF that
moves a goal effector) and one point per goal (its effector point); each point hangs from
the nearest pivot above it. A joint that sits on its parent pivot (the Panda's joints 1-2
and 5-6), or moves none of the points hanging from it (a twist about its own bone), is no
pivot: it joins its parent's, whose fit turns the joints of the group together. A joint
whose only points are goals lying on its axes (the Panda's joint 7) moves no goal and is
left out. A link is the body a pivot's joints move, up to the next pivots. One iteration:

1. backward, tip to root, on rigid motions of the links: a goal's link moves so its point
   lies on the target and the points above stay as near as they are (the best rotation
   about the target); the link above a pivot first follows that pivot's link, then turns
   about the pivot's joint axes (moved with it), innermost DOF first, each by the angle
   within the joint's limits that brings the points above nearest to where they are. A
   sub-base takes the rigid motion that best fits the mean of its children's proposals. A
   point's wanted place is where its link's motion takes it (a goal's: its target).
2. forward, root to tip, on the joints (forward kinematics after each pivot): a pivot's
   joints turn so the points below best reach their wanted places, a weighted least-squares
   fit where its own children weigh 1 and the points further down 1e-3 (they choose only
   what the bones leave free, the twist that sets the plane of a hinge below). A quaternion
   joint takes the best rotation at once; a 3-DOF `Ball` too (the in-limit Euler angles
   nearest), then DOF by DOF where a limit clamped it; hinges and groups go DOF by DOF (the
   closed-form best angle about each moved axis, up to three sweeps), within the limits.

Three rules keep an attempt from stalling short of the goals. Once an iteration removes
less than a fifth of the cost, the rest of the attempt weighs the goal points 100 in every
fit (the FABRIK points still choose what the goals leave free): FABRIK's fixed points need
not be the goals' local minima, these nearly are. A DOF fit stays min(0.01 rad, 0.3 error /
length) inside a limit: a limb resting exactly straight on its knee limit, the goal nearer
than its reach, is a saddle no single joint can leave. Where two successive steps point the
same way (cosine > 0.9) the step is stretched 2, 4, ... 64 times while the cost falls
(FABRIK converges linearly).

The returned q is the truth: errors and success are measured by forward kinematics at q,
never on the FABRIK points. Translational DOFs (a `Free` root, a `Prismatic`) are not FABRIK
points: after the forward pass each one, parent first, takes its exact least-squares step
toward the goals it moves (the weighted mean error along its axis). Position goals only.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .. import joints as jt
from ..goals import POSITION
from ..joints import QUATERNION, TRANSLATION
from ..kernels.layout import G_TARGET, G_WEIGHT
from ..kernels.rotation import axis_angle_matrix, best_rotation, nearest_angle
from ..model import Model
from .analytic import turn_joint
from .attempts import State, evaluate, require, run_attempts, stepwise
from .options import Options
from .result import Result
from .units import (
    Unit,
    correlation,
    goal_moves,
    hinge_angle,
    joint_units,
    translate_unit,
    turn_quaternion,
    world_points,
)

# Weight of the points below a pivot's own children in its fit (the children weigh 1).
_DEEPER_WEIGHT = 1e-3
_GOAL_WEIGHT = 100.0  # weight of the goal points in every fit once FABRIK slows down
_SLOW = 0.8  # an iteration keeping more than this fraction of the cost is slow
_MARGIN = 0.01  # [rad] the most a DOF fit stays inside a limit
# ... and at most this times the largest goal error over the model's length: the margin
# fades as the goals are reached (at 1, joints held off their limits could hold the error)
_MARGIN_GAIN = 0.3
_SWEEPS = 3  # DOF-by-DOF sweeps of a pivot with several DOFs, at most
_SETTLED = 1e-6  # [rad] a sweep moving no DOF more than this ends them
_SAME_WAY = 0.9  # cosine between successive steps above which a step is stretched
_STRETCHES = (2.0, 4.0, 8.0, 16.0, 32.0, 64.0)
_COINCIDENT = 1e-9  # points nearer than this times the model's length are one place

Motion = tuple[np.ndarray, np.ndarray]  # rigid motion (R (3, 3), t (3,)): x -> R x + t


@dataclass(frozen=True)
class _Tree:
    """The FABRIK points: pivots 0..nb-1 (parents first), then one point per goal.

    Attributes:
        pivots: (nb,) frame whose world origin is each pivot (its group's first joint).
        units: per pivot, the rotation units of its joints, innermost first.
        ball: per pivot, True for a lone `Ball` with its 3 DOFs free.
        parent: (n,) each point's parent pivot, -1 for none.
        children: per point, the points hanging from it.
        below: per pivot, every point below it.
        above: per point, the pivots above it, nearest first.
    """

    pivots: list[int]
    units: list[list[Unit]]
    ball: list[bool]
    parent: np.ndarray
    children: list[np.ndarray]
    below: list[np.ndarray]
    above: list[np.ndarray]


def _point_tree(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                scale: np.ndarray) -> _Tree:
    """The pivots of the joints that bend toward the goals, grouped at q0 (module docstring).

    Locked DOFs (lower == upper) are no units. Bottom-up, a joint whose only points are goals
    it cannot move (they lie on its axes) is left out; a joint that is its parent pivot's
    only child and sits on it, or moves none of its own points, joins the parent's group
    (not a quaternion joint, whose best rotation is taken at once).
    """
    moves = goal_moves(model, goal_int)
    lower, upper = model.lower, model.upper
    pivots, units = [], []
    for j in range(len(model.nodes)):
        free = [u for u in joint_units(model, j, scale) if u.kind == QUATERNION or
                (u.kind != TRANSLATION and lower[u.coord] < upper[u.coord])]
        if moves[j].any() and free:
            pivots.append(j)
            units.append(free)
    pivot_of = {j: k for k, j in enumerate(pivots)}
    nb = len(pivots)
    parent = np.array([_pivot_above(model, model.nodes[j].parent, pivot_of) for j in pivots]
                      + [_pivot_above(model, int(f), pivot_of) for f in goal_int[:, 1]])
    state = evaluate(model, q0, goal_int, goal_flt)
    x = np.concatenate([state.world[pivots, :3, 3], world_points(state, goal_int, goal_flt)])
    near = _COINCIDENT * model.characteristic_length
    alive = np.ones(parent.size, dtype=bool)
    for k in reversed(range(nb)):  # children first
        kids = np.flatnonzero(alive & (parent == k))
        a = parent[k]
        turns_kids = _moves(state, units[k], x[kids], near)
        if not turns_kids and (kids >= nb).all() and all(
                _rigid(model, scale, pivots[k], int(goal_int[g - nb, 1])) for g in kids):
            parent[kids] = a  # it turns its goals about themselves only
        elif (a >= 0 and list(np.flatnonzero(alive & (parent == a))) == [k]
              and all(u.kind != QUATERNION for u in units[a] + units[k])
              and (not turns_kids or np.linalg.norm(x[k] - x[a]) <= near)):
            units[a] += units[k]
            parent[kids] = a
        else:
            continue
        alive[k] = False
    keep = np.flatnonzero(alive)
    index = np.cumsum(alive) - 1
    parent = np.where(parent[keep] >= 0, index[np.maximum(parent[keep], 0)], -1)
    kept = keep[keep < nb]
    pivots = [pivots[k] for k in kept]
    units = [list(reversed(units[k])) for k in kept]
    ball = [isinstance(model.nodes[j].joint, jt.Ball) and len(u) == 3
            for j, u in zip(pivots, units, strict=True)]
    return _Tree(pivots, units, ball, parent,
                 [np.flatnonzero(parent == k) for k in range(parent.size)],
                 [_all_below(parent, k) for k in range(len(pivots))],
                 [_chain_above(parent, k) for k in range(parent.size)])


def _pivot_above(model: Model, frame: int, pivot_of: dict[int, int]) -> int:
    """The pivot of the nearest bending joint at or above `frame`, -1 if none."""
    while frame >= 0 and frame not in pivot_of:
        frame = model.nodes[frame].parent
    return pivot_of.get(frame, -1)


def _rigid(model: Model, scale: np.ndarray, top: int, frame: int) -> bool:
    """True when nothing moves `frame` relative to its ancestor `top` (no slide, no mimic)."""
    while frame != top:
        node = model.nodes[frame]
        if isinstance(node.joint, jt.Mimic) or any(
                u.kind == TRANSLATION and model.lower[u.coord] < model.upper[u.coord]
                for u in joint_units(model, frame, scale)):
            return False
        frame = node.parent
    return True


def _all_below(parent: np.ndarray, k: int) -> np.ndarray:
    """Indices (sorted) of the points below point k."""
    out, todo = [], [k]
    while todo:
        kids = np.flatnonzero(parent == todo.pop())
        out += kids.tolist()
        todo += kids.tolist()
    return np.array(sorted(out), dtype=np.int64)


def _chain_above(parent: np.ndarray, k: int) -> np.ndarray:
    """Indices of the points above point k, nearest first."""
    out = []
    while parent[k] >= 0:
        k = int(parent[k])
        out.append(k)
    return np.array(out, dtype=np.int64)


def _moves(state: State, units: list[Unit], y: np.ndarray, near: float) -> bool:
    """True when a rotation unit moves one of the points `y` (n, 3) by turning."""
    for u in units:
        d = y - state.col_point[u.column]
        if u.kind != QUATERNION:
            axis = state.col_axis[u.column]
            d = d - np.outer(d @ axis, axis)
        if (np.linalg.norm(d, axis=1) > near).any():
            return True
    return False


class _Fabrik:
    """One FABRIK iteration (``step(state, deadline) -> state``) and its attempt's memory."""

    def __init__(self, model: Model, goal_int: np.ndarray, goal_flt: np.ndarray,
                 q0: np.ndarray, scale: np.ndarray):
        self.model, self.goal_int, self.goal_flt, self.scale = model, goal_int, goal_flt, scale
        self.tree = _point_tree(model, goal_int, goal_flt, q0, scale)
        moves = goal_moves(model, goal_int)
        self.slides = [(u, np.flatnonzero(moves[j])) for j in range(len(model.nodes))
                       for u in joint_units(model, j, scale) if u.kind == TRANSLATION
                       and moves[j].any()]
        self.weight_sq = goal_flt[:, G_WEIGHT] ** 2
        self.targets = goal_flt[:, G_TARGET:G_TARGET + 3]
        self.nb = len(self.tree.pivots)
        # the attempt's memory: its last state, last step (nv,), and whether it is slow
        self._last: State | None = None
        self._step = np.zeros(0)
        self._slow = False

    def positions(self, state: State) -> np.ndarray:
        """(n_points, 3) world positions: pivots, then goal effector points."""
        return np.concatenate([state.world[self.tree.pivots, :3, 3],
                               world_points(state, self.goal_int, self.goal_flt)])

    def __call__(self, state: State, deadline: float = np.inf) -> State:
        """One iteration: backward pass, forward pass, slides, then the stretch of the step.

        Past `deadline` the remaining joints keep their values (the time limit holds).
        """
        start = state
        if start is not self._last:  # a new attempt
            self._step, self._slow = np.zeros(0), False
        wanted = self.backward(start, deadline)
        if wanted is None:
            return state
        tree = self.tree
        for k in range(self.nb):
            if time.perf_counter() > deadline:
                return state
            below = tree.below[k]
            w = np.where(tree.parent[below] == k, 1.0, _DEEPER_WEIGHT)
            if self._slow:
                w[below >= self.nb] = _GOAL_WEIGHT
            q = self._fit(state, k, self.positions(state)[below], wanted[below], w)
            state = evaluate(self.model, q, self.goal_int, self.goal_flt)
        for unit, goals in self.slides:
            d = self.targets[goals] - world_points(state, self.goal_int[goals],
                                                   self.goal_flt[goals])
            q = translate_unit(self.model, state, unit, d, self.weight_sq[goals])
            state = evaluate(self.model, q, self.goal_int, self.goal_flt)
        state = self._stretch(start, state, deadline)
        self._slow = self._slow or state.cost > _SLOW * start.cost
        self._last = state
        return state

    def backward(self, state: State, deadline: float = np.inf) -> np.ndarray | None:
        """(n_points, 3) the wanted place of every point, from the backward pass at `state`.

        None past `deadline`.
        """
        x = self.positions(state)
        tree, nb = self.tree, self.nb
        wanted = x.copy()
        wanted[nb:] = self.targets
        motions: list[Motion] = [(np.eye(3), np.zeros(3))] * nb
        for k in reversed(range(nb)):
            if time.perf_counter() > deadline:
                return None
            proposals = [self._goal_motion(x, c) if c >= nb else
                         self._link_above(state, x, c, motions[c]) for c in tree.children[k]]
            motions[k] = proposals[0] if len(proposals) == 1 else \
                self._mean_motion(x, k, proposals)
            rot, shift = motions[k]
            wanted[k] = rot @ x[k] + shift
        return wanted

    def _goal_motion(self, x: np.ndarray, g: int) -> Motion:
        """Goal point g's link: the point on its target, the points above kept near."""
        target = self.targets[g - self.nb]
        up = self.tree.above[g]
        rot = best_rotation(correlation(x[up] - x[g], x[up] - target, np.ones(up.size)))
        return rot, target - rot @ x[g]

    def _link_above(self, state: State, x: np.ndarray, c: int, motion: Motion) -> Motion:
        """The link above pivot c, given the motion of c's link (module docstring)."""
        rot, shift = motion
        up = self.tree.above[c]
        if not up.size:
            return motion
        y = x[up] @ rot.T + shift
        w = np.ones(up.size)
        q, lower, upper = state.q, self.model.lower, self.model.upper
        for unit in self.tree.units[c]:
            point = rot @ state.col_point[unit.column] + shift
            corr = correlation(y - point, x[up] - point, w)
            if unit.kind == QUATERNION:
                turn = best_rotation(corr)
            else:  # the link above turns by -delta where the joint turns by delta
                axis = rot @ state.col_axis[unit.column]
                now = q[unit.coord]
                new = nearest_angle(now, now - hinge_angle(axis, corr), lower[unit.coord],
                                    upper[unit.coord])
                turn = axis_angle_matrix(axis, now - new)
            y = (y - point) @ turn.T + point
            rot, shift = turn @ rot, turn @ (shift - point) + point
        return rot, shift

    def _mean_motion(self, x: np.ndarray, k: int, proposals: list[Motion]) -> Motion:
        """The rigid motion best fitting the mean of the proposals' images of k's points."""
        key = np.concatenate([[k], self.tree.children[k]])
        here = x[key]
        there = np.mean([here @ r.T + t for r, t in proposals], axis=0)
        c0, c1 = here.mean(axis=0), there.mean(axis=0)
        rot = best_rotation(correlation(here - c0, there - c1, np.ones(key.size)))
        return rot, c1 - rot @ c0

    def _fit(self, state: State, k: int, a: np.ndarray, b: np.ndarray,
             w: np.ndarray) -> np.ndarray:
        """New q with pivot k's joints turned to best move points `a` (n, 3) onto `b`."""
        units = self.tree.units[k]
        pivot = state.col_point[units[0].column]
        if units[0].kind == QUATERNION:
            return turn_quaternion(self.model, state, units[0], best_rotation(
                correlation(a - pivot, b - pivot, w)), self.scale)
        lower, upper = self.model.lower, self.model.upper
        if self.tree.ball[k]:
            q = turn_joint(self.model, state, self.tree.pivots[k], best_rotation(
                correlation(a - pivot, b - pivot, w)), self.scale)
            coords = [u.coord for u in units]
            if ((q[coords] > lower[coords]) & (q[coords] < upper[coords])).all():
                return q
            state = evaluate(self.model, q, self.goal_int, self.goal_flt)
            a = self.positions(state)[self.tree.below[k]]
        margin = min(_MARGIN, _MARGIN_GAIN * float(state.errors[:, 0].max())
                     / self.model.characteristic_length)
        q = state.q.copy()
        cols = [u.column for u in units]
        axes, points = state.col_axis[cols], state.col_point[cols]
        wb = w[:, None] * b
        for _ in range(_SWEEPS if len(units) > 1 else 1):
            moved = 0.0
            for i, unit in enumerate(units):
                c, lo, hi = unit.coord, float(lower[unit.coord]), float(upper[unit.coord])
                point = points[i]
                corr = (a - point).T @ (wb - np.outer(w, point))
                now = float(q[c])
                new = nearest_angle(now, now + hinge_angle(axes[i], corr), lo, hi)
                if hi - lo > 4.0 * margin:
                    new = min(max(new, lo + margin), hi - margin)
                if new == now:
                    continue
                turn = axis_angle_matrix(axes[i], new - now)
                q[c] = new
                moved = max(moved, abs(new - now))
                # the points, and the units inside this one, turn with it
                a = (a - point) @ turn.T + point
                if i:
                    axes[:i] = axes[:i] @ turn.T
                    points[:i] = (points[:i] - point) @ turn.T + point
            if moved < _SETTLED:
                break
        return q

    def _stretch(self, start: State, state: State, deadline: float) -> State:
        """`state`, or further along the step from `start` where it goes the way of the last."""
        model = self.model
        step = model.difference(state.q, start.q)
        previous, self._step = self._step, step
        norms = float(np.linalg.norm(step) * np.linalg.norm(previous))
        if previous.size == 0 or norms == 0.0 or step @ previous < _SAME_WAY * norms:
            return state
        for stretch in _STRETCHES:
            if time.perf_counter() > deadline:
                break
            trial = evaluate(model, model.clamp(model.integrate(start.q, stretch * step)),
                             self.goal_int, self.goal_flt)
            if trial.cost >= state.cost:
                break
            state = trial
        self._step = model.difference(state.q, start.q)
        return state


def solve_fabrik(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                 options: Options, scale: np.ndarray) -> Result:
    """FABRIK for Position goals on chains and trees with several effectors.

    See the module docstring for the point tree and the two passes in joint space.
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
    return run_attempts(model, goal_int, goal_flt, q0, options, scale, "fabrik",
                        stepwise(_Fabrik(model, goal_int, goal_flt, q0, scale), options))
