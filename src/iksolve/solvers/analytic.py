"""The analytic two-bone limb (hip - knee - ankle), and turning a 3-DOF joint to a rotation.

`solve_analytic` solves one Position goal on a limb: the two joints nearest the effector that
can move it (those above hold, as in a game engine's two-bone IK; ``base=`` says so
explicitly), an upper 3-DOF rotational joint (a `Ball` or a `Spherical`, the "hip") and a
lower hinge (the "knee": a `Hinge`, or any joint with one rotation that can move, such as a
``.skel`` knee, a `Ball` with two axes locked by equal limits, which turns about its free
axis as the locked angles place it). Joints that cannot move the effector point do not
count: those with no free DOF or only locked ones, and the effector frame's own rotational
joint when the point is its origin (it turns the point about itself). The knee angle comes
from the law of cosines written for a general hinge (the effector and the hip may sit off
the knee's plane):
``|E(theta) - H|^2 = c0 + c1*cos(theta - psi)`` is solved for the hip-target distance. The
swivel is the plane of the current pose, or of the `pole` option (a world point the knee
should point toward): the hip then turns the limb so that the effector lies on the
hip-target line while the knee stays in the plane through the hip, the current knee (or the
pole) and the target, on that side. Where the target is out of reach the limb points
straight at it (or folds fully when it is too close). Exact in one step (to rounding) when
the answer is within the limits. Where the hip's limits break it, the limb is turned about
the hip-target line (the swivel, which keeps the effector on the target) by 10, -10, 20,
... 180 degrees until an answer is within them; when none is, the best is clamped and
reported (success False). A target the knee cannot bring into reach stops the search at the
first swivel that is as close as the knee allows.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from .. import joints as jt
from ..errors import InputError
from ..geometry import align_axis_angle
from ..goals import POSITION
from ..joints import QUATERNION, ROTATION
from ..kernels.layout import G_FRAME, G_TARGET, G_TOLERANCE
from ..kernels.rotation import axis_angle_matrix, in_limit_angle
from ..model import Model
from .attempts import State, better, evaluate, finish
from .options import Options
from .result import Result
from .units import Unit, joint_units, turn_quaternion, world_points

_TWO_PI = 2.0 * np.pi
# Turns of the limb about the hip-target line tried, nearest the wanted plane first, when
# that plane's answer breaks the hip's limits: every one keeps the effector on the target.
_SWIVELS = np.radians([0.0, *[sign * a for a in range(10, 180, 10) for sign in (1, -1)], 180.0])
_GIMBAL = 1e-9  # |cos(middle angle)| below which an Euler decomposition is at gimbal lock
_DEGENERATE = 1e-12


# ----------------------------------------------------------------- turning a 3-DOF joint
def _euler_angles(rot: np.ndarray, axes: tuple[int, int, int], gamma: float) -> np.ndarray:
    """Angles (alpha, beta, gamma) with ``rot = R_i(alpha) R_j(beta) R_k(gamma)``.

    Args:
        rot: (3, 3) rotation.
        axes: (i, j, k), a permutation of the coordinate axes (0, 1, 2).
        gamma: the last angle to keep at gimbal lock (where only alpha +- gamma is defined).
    """
    i, j, k = axes
    s = 1.0 if (j - i) % 3 == 1 else -1.0
    cos_beta = np.hypot(rot[i, i], rot[i, j])
    beta = np.arctan2(s * rot[i, k], cos_beta)
    if cos_beta > _GIMBAL:
        alpha = np.arctan2(-s * rot[j, k], rot[k, k])
        gamma = np.arctan2(-s * rot[i, j], rot[i, i])
    else:
        unit = np.eye(3)
        rest = rot @ axis_angle_matrix(unit[k], gamma).T @ axis_angle_matrix(unit[j], beta).T
        alpha = np.arctan2(rest[(i + 2) % 3, (i + 1) % 3], rest[(i + 1) % 3, (i + 1) % 3])
    return np.array([alpha, beta, gamma])


def _closest_solution(solutions: list[np.ndarray], current: np.ndarray, lower: np.ndarray,
                      upper: np.ndarray) -> np.ndarray:
    """The best of equivalent angle triples (each angle also up to 2*pi), not yet clamped.

    Best: within the limits (else least outside them), then moving least from `current`.
    Each angle picks its own 2*pi shift by that rule; triples compare by the sums. In plain
    floats: numpy's calls on 3-vectors made it the slowest step of a swivel search.
    """
    now, low, high = current.tolist(), lower.tolist(), upper.tolist()
    best, best_key = current, (np.inf, np.inf)
    for angles in solutions:
        picked, outside, move = [], 0.0, 0.0
        for angle, c, lo, hi in zip(angles.tolist(), now, low, high, strict=True):
            base = angle + _TWO_PI * round((c - angle) / _TWO_PI)
            out, step, value = min((max(lo - x, 0.0) + max(x - hi, 0.0), abs(x - c), x)
                                   for x in (base - _TWO_PI, base, base + _TWO_PI))
            picked.append(value)
            outside += out
            move += step
        if (outside, move) < best_key:
            best, best_key = np.array(picked), (outside, move)
    return best


def _ball_turner(model: Model, state: State, node: int) -> Callable[[np.ndarray], np.ndarray]:
    """For an Euler `Ball`: world rotation (3, 3) -> new q with the ball turned by it.

    What does not depend on the rotation (the axes, the frame before the ball, the limits)
    is read once, so a search over many rotations of one state pays for it once.
    """
    arrays = model.arrays
    joint_int, prim_int, prim_flt = arrays.joint_int, arrays.prim_int, arrays.prim_flt
    prims = range(joint_int[node, 1], joint_int[node, 2])
    coords = np.array([prim_int[p, 1] for p in prims])
    i, j, k = (int(np.argmax(prim_flt[p, 0:3])) for p in prims)
    parent = joint_int[node, 0]
    before = model.arrays.origin[node, :3, :3]  # the joint frame's world rotation at zero angles
    if parent >= 0:
        before = state.world[parent, :3, :3] @ before
    before_t, frame = before.T, state.world[node, :3, :3]
    current = state.q[coords]
    lower, upper = model.lower[coords], model.upper[coords]

    def turned(rotation: np.ndarray) -> np.ndarray:
        first = _euler_angles(before_t @ rotation @ frame, (i, j, k), current[2])
        second = first + np.array([np.pi, np.pi - 2.0 * first[1], np.pi])
        q = state.q.copy()
        q[coords] = np.clip(_closest_solution([first, second], current, lower, upper),
                            lower, upper)
        return q

    return turned


def has_full_rotation(model: Model, node: int, scale: np.ndarray) -> bool:
    """True when the frame's joint moves by 3 free rotations only.

    That is a `Ball` with all 3 DOFs free, or a quaternion joint (`Spherical`, or `Free`
    with its translations frozen).
    """
    units = joint_units(model, node, scale)
    if isinstance(model.nodes[node].joint, jt.Ball):
        return len(units) == 3
    return (len(units) == 1 and units[0].kind == QUATERNION
            and bool(np.all(scale[units[0].dofs] > 0.0)))


def turn_joint(model: Model, state: State, node: int, rotation: np.ndarray,
               scale: np.ndarray) -> np.ndarray:
    """New q (nq,) with a 3-DOF rotational joint turned by a world rotation about its origin.

    A quaternion joint turns exactly (`Model.integrate`); a `Ball` takes the Euler angles of
    its new local rotation, the solution (of the two, up to 2*pi) within the limits nearest
    its current angles, clamped to the limits when none is within them.

    Args:
        model: the figure.
        state: the current state (q and kinematics).
        node: a frame whose joint passes `has_full_rotation`.
        rotation: (3, 3) world rotation to apply to the frame.
        scale: (nv,) column scale (0: frozen).
    """
    return joint_turner(model, state, node, scale)(rotation)


def joint_turner(model: Model, state: State, node: int,
                 scale: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """`turn_joint` of one state as a function of the rotation (3, 3) alone."""
    if isinstance(model.nodes[node].joint, jt.Ball):
        return _ball_turner(model, state, node)
    unit = next(u for u in joint_units(model, node, scale) if u.kind == QUATERNION)
    return lambda rotation: turn_quaternion(model, state, unit, rotation, scale)


# ----------------------------------------------------------------- the two-bone limb
def _movable_units(model: Model, node: int, scale: np.ndarray) -> list[Unit]:
    """The units of a frame's joint that can move: free, and apart limits where scalar.

    Free: scale > 0. A scalar unit whose limits are equal (a ``.skel`` axis locked at
    ``[0, 0]``) cannot move.
    """
    return [u for u in joint_units(model, node, scale)
            if u.kind == QUATERNION or model.lower[u.coord] < model.upper[u.coord]]


def _moving_joints(model: Model, state: State, frame: int, point: np.ndarray,
                   scale: np.ndarray) -> list[int]:
    """Frames, from `frame` up to the root, whose joints can move the world `point` (3,).

    A joint with no movable unit does not, nor does a rotational joint below every moving
    one whose pivot is at the point (an effector frame's own joint turns its origin about
    itself).
    """
    near = _DEGENERATE * max(model.characteristic_length, float(np.abs(point).max()))
    moving: list[int] = []
    for j in model.ancestors(frame):
        units = _movable_units(model, j, scale)
        if not units:
            continue
        if not moving and all(u.kind in (ROTATION, QUATERNION)
                              and np.abs(state.col_point[u.column] - point).max() <= near
                              for u in units):
            continue
        moving.append(j)
    return moving


def _limb(model: Model, state: State, goal_int: np.ndarray, goal_flt: np.ndarray,
          scale: np.ndarray) -> tuple[int, Unit]:
    """(hip frame, knee unit) of a two-bone problem at `state`.

    Raises:
        InputError: not exactly one Position goal, or the two joints nearest the effector
            that move it are not a 3-DOF rotational joint (Ball/Spherical, all 3 DOFs
            movable) above a hinge (one rotation movable).
    """
    need = ("method 'analytic' needs a two-bone limb: one Position goal whose effector is "
            "moved by two joints nearest it, an upper Ball or Spherical joint (all 3 DOFs "
            "movable) and a lower hinge (a Hinge, or a joint with one rotation movable and "
            "the rest frozen or locked by equal limits)")
    if goal_int.shape[0] != 1 or goal_int[0, 0] != POSITION:
        raise InputError(f"{need}; got {goal_int.shape[0]} goal(s) of kinds "
                         f"{goal_int[:, 0].tolist()} (Position is {POSITION})")
    moving = _moving_joints(model, state, int(goal_int[0, G_FRAME]),
                            world_points(state, goal_int, goal_flt)[0], scale)
    names = [model.joint_names[j] for j in moving]
    moved = f"the effector is moved by {len(moving)} joint(s) {names}"
    if len(moving) < 2:
        raise InputError(f"{need}; {moved}")
    knee, hip = moving[:2]  # the limb; the joints above the hip hold, as base= would say
    if len(moving) > 2:
        need = f"{need}; {moved}, of which the two nearest it make the limb"
    hip_units = _movable_units(model, hip, scale)
    if not (has_full_rotation(model, hip, scale) and _dof_count(hip_units) == 3):
        raise InputError(f"{need}; upper joint {names[1]!r} is a "
                         f"{type(model.nodes[hip].joint).__name__} with "
                         f"{_dof_count(hip_units)} movable DOF(s)")
    knee_units = _movable_units(model, knee, scale)
    if len(knee_units) != 1 or knee_units[0].kind != ROTATION:
        raise InputError(f"{need}; lower joint {names[0]!r} is a "
                         f"{type(model.nodes[knee].joint).__name__} with "
                         f"{_dof_count(knee_units)} movable DOF(s), not one rotation")
    chain = model.ancestors(int(goal_int[0, G_FRAME]))
    followers = [model.joint_names[j] for j in chain[:chain.index(hip)]
                 if isinstance(model.nodes[j].joint, jt.Mimic)]
    if followers:
        raise InputError(f"{need}; mimic joints {followers} also move the limb")
    return hip, knee_units[0]


def _dof_count(units: list[Unit]) -> int:
    """How many DOFs the units hold."""
    return sum(len(u.dofs) for u in units)


def _knee_terms(state: State, knee_column: int, hip: np.ndarray,
                effector: np.ndarray) -> tuple[float, float, float]:
    """(c0, c1, psi): ``|E(theta) - H|^2 = c0 + c1*cos(theta - psi)`` for a knee turn theta."""
    axis = state.col_axis[knee_column]
    knee = state.col_point[knee_column]
    e, h = effector - knee, knee - hip
    e_par, h_par = e @ axis, h @ axis
    e_perp, h_perp = e - e_par * axis, h - h_par * axis
    c0 = e @ e + h @ h + 2.0 * e_par * h_par
    sine = _cross(axis, e_perp) @ h_perp
    cosine = e_perp @ h_perp
    return float(c0), 2.0 * float(np.hypot(sine, cosine)), float(np.arctan2(sine, cosine))


def _reach(terms: tuple[float, float, float], current: float, angle: float) -> float:
    """The hip-effector distance with the knee at `angle`; `terms` (`_knee_terms`) at `current`."""
    c0, c1, psi = terms
    return float(np.sqrt(max(c0 + c1 * np.cos(angle - current - psi), 0.0)))


def _knee_angle(model: Model, state: State, coord: int, terms: tuple[float, float, float],
                distance: float) -> float:
    """The knee coordinate that gives the hip-effector `distance`.

    The nearest such angle within the limits; else the in-limit angle whose distance is
    closest (the limb straight, or folded, where the target is out of reach).
    """
    c0, c1, psi = terms
    current, lower, upper = state.q[coord], model.lower[coord], model.upper[coord]
    opening = np.arccos(np.clip((distance ** 2 - c0) / c1, -1.0, 1.0))
    exact = [in_limit_angle(current, current + psi + sign * opening, lower, upper)
             for sign in (1.0, -1.0)]
    inside = [a for a in exact if not np.isnan(a)]
    if inside:
        return min(inside, key=lambda a: abs(a - current))
    ends = [x for x in (lower, upper) if np.isfinite(x)]
    return min(ends, key=lambda a: abs(_reach(terms, current, a) - distance))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of two 3-vectors (`np.cross` costs ~25 us a call here, this ~2)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _unit(v: np.ndarray) -> np.ndarray | None:
    """The unit vector along `v`, or None when `v` is (nearly) zero."""
    norm = float(np.linalg.norm(v))
    return v / norm if norm > _DEGENERATE else None


def _swing(hip: np.ndarray, knee: np.ndarray, effector: np.ndarray,
           target: np.ndarray, pole: np.ndarray | None = None) -> np.ndarray:
    """The world rotation (3, 3) about the hip that puts the effector on the hip-target line.

    The knee ends in the plane through hip, `pole` (default: the current knee) and target, on
    the pole's side.
    """
    x_s, x_t = _unit(effector - hip), _unit(target - hip)
    if x_s is None or x_t is None:
        return np.eye(3)
    k = knee - hip
    p = k if pole is None else pole - hip
    y_s = _unit(k - (k @ x_s) * x_s)
    y_t = _unit(p - (p @ x_t) * x_t)
    if y_s is None or y_t is None:  # straight limb, or knee on the target line: shortest arc
        axis, angle = align_axis_angle(x_s, x_t)
        return axis_angle_matrix(axis, angle)
    source = np.column_stack([x_s, y_s, _cross(x_s, y_s)])
    wanted = np.column_stack([x_t, y_t, _cross(x_t, y_t)])
    return wanted @ source.T


def solve_analytic(model: Model, goal_int: np.ndarray, goal_flt: np.ndarray, q0: np.ndarray,
                   options: Options, scale: np.ndarray) -> Result:
    """Closed-form two-bone IK (law of cosines, current-plane swivel); see the module docstring.

    One iteration per swivel tried (1 when the wanted plane's answer is within the limits);
    no restarts. Success is re-checked from the goal errors at the answer, so a clamped
    (limit-violating) or unreachable answer reports success False.

    Args:
        model: the figure; the two joints nearest the effector that move it must be a
            Ball/Spherical "hip" above a hinge "knee" (the joints above them hold).
        goal_int: (1, 3) one encoded Position goal (`iksolve.goals.encode_goals`).
        goal_flt: (1, GOAL_FLOATS) its floats.
        q0: (nq,) start, within limits: its knee position sets the swivel plane.
        options: solve options (tolerances).
        scale: (nv,) column scale, 0 for frozen DOFs.

    Returns:
        The `Result`, ``method="analytic"``.

    Raises:
        InputError: the goal or model is not a two-bone problem (the message says why), or
            the knee cannot change the hip-effector distance (effector on the knee axis).
    """
    start = time.perf_counter()
    state0 = evaluate(model, q0, goal_int, goal_flt)
    hip, unit = _limb(model, state0, goal_int, goal_flt, scale)
    knee = unit.node
    hip_point = state0.world[hip, :3, 3].copy()
    target = goal_flt[0, G_TARGET:G_TARGET + 3]
    terms = _knee_terms(state0, unit.column, hip_point, world_points(state0, goal_int,
                                                                       goal_flt)[0])
    if terms[1] <= _DEGENERATE * max(terms[0], _DEGENERATE):
        raise InputError(f"method 'analytic': knee {model.joint_names[knee]!r} cannot change the "
                         "hip-effector distance (effector on the knee axis, or knee at the hip)")
    q = state0.q.copy()
    distance = float(np.linalg.norm(target - hip_point))
    q[unit.coord] = _knee_angle(model, state0, unit.coord, terms, distance)
    # no swivel brings the effector closer than the knee's distance allows
    reach_gap = abs(_reach(terms, state0.q[unit.coord], q[unit.coord]) - distance)
    own = goal_flt[0, G_TOLERANCE]
    closest = reach_gap + (own if own >= 0 else options.tolerance)
    bent = evaluate(model, q, goal_int, goal_flt)
    pole = None if options.pole is None else np.asarray(options.pole, dtype=float)
    turn = _swing(hip_point, bent.col_point[unit.column],
                  world_points(bent, goal_int, goal_flt)[0], target, pole)
    line = _unit(target - hip_point)
    history, answer = [state0.history_row()], None
    turned = joint_turner(model, bent, hip, scale)
    for swivel in (_SWIVELS if line is not None else _SWIVELS[:1]):
        rotation = turn if swivel == 0.0 else axis_angle_matrix(line, swivel) @ turn
        trial = evaluate(model, turned(rotation), goal_int, goal_flt)
        history.append(trial.history_row())
        if answer is None or better(trial, answer, options):
            answer = trial
        if answer.within(options) or answer.errors[0, 0] <= closest:
            break
    assert answer is not None
    status = "converged" if answer.within(options) else "local_minimum"
    return finish(model, goal_int, goal_flt, answer.q, options, "analytic", status,
                  len(history) - 1, history, 0, time.perf_counter() - start)
