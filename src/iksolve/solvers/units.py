"""Joint units and their closed-form best moves: the coordinate steps of CCD, FABRIK, analytic.

A unit is what one coordinate step moves: a scalar DOF (a hinge, an Euler angle, a slide),
or a quaternion joint's three. Its best move toward vector pairs (as they are, as wanted)
is closed-form: ``atan2`` about a hinge axis, a weighted Kabsch fit for a quaternion, the
mean projection for a slide.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..joints import QUATERNION
from ..kernels.layout import G_FRAME, G_POINT
from ..kernels.rotation import best_rotation, nearest_angle, rotvec_from_matrix
from ..model import Model
from .attempts import State


def world_points(state: State, goal_int: np.ndarray, goal_flt: np.ndarray) -> np.ndarray:
    """(ng, 3) world position of each goal's effector point."""
    frames = goal_int[:, G_FRAME]
    local = goal_flt[:, G_POINT:G_POINT + 3, None]
    return (state.world[frames, :3, :3] @ local)[:, :, 0] + state.world[frames, :3, 3]


def goal_moves(model: Model, goal_int: np.ndarray) -> np.ndarray:
    """(nj, ng) bool: frame j is the effector of goal g or one of its ancestors."""
    out = np.zeros((len(model.nodes), goal_int.shape[0]), dtype=bool)
    for g, frame in enumerate(goal_int[:, G_FRAME]):
        out[model.ancestors(int(frame)), g] = True
    return out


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
    joint_int, prim_int = model.arrays.joint_int, model.arrays.prim_int
    units = []
    for p in range(joint_int[node, 1], joint_int[node, 2]):
        kind, coord, column = int(prim_int[p, 0]), int(prim_int[p, 1]), int(prim_int[p, 2])
        dof = int(model.arrays.col_int[column, 1])
        if model._dof_owner[dof] != node:
            continue
        end = dof + (3 if kind == QUATERNION else 1)
        if scale[dof:end].max() > 0.0:
            units.append(Unit(kind, node, column, coord, np.arange(dof, end)))
    return units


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
