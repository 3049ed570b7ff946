"""Compiled forward kinematics, geometric Jacobians and configuration integration.

The model is flattened (see `iksolve.model.Model`) into:

- ``joint_int`` (nj, 5) int64: parent (-1 for a root), first and end primitive, first and
  end Jacobian column.
- ``origin`` (nj, 4, 4): constant transform from the parent frame to the joint frame.
- ``prim_int`` (np, 5) int64: kind, global coordinate index, first column, and for custom
  joints the index of their transform and of their first derivative matrix.
- ``prim_flt`` (np, 5): axis (3), multiplier, bias; a primitive's value is
  ``multiplier * q[coordinate] + bias`` (mimic joints use a leader's coordinate).
- ``col_int`` (nc, 2) int64: column kind (ROTATION, TRANSLATION or CUSTOM) and tangent index;
  ``col_mult`` (nc,): multiplier of the column in the Jacobian.

Column geometry written by `forward_kinematics`: for a rotation column the world axis a'
and a point r' on it, giving the column [a' x (e - r'); a']; for a translation column the
world axis a', giving [a'; 0]; for a custom column the world twist (w, v) of the DOF, giving
[v + w x e; w].
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..joints import QUATERNION, ROTATION, TRANSLATION
from .rotation import (
    quat_from_rotvec_scalars,
    quat_multiply_scalars,
    quat_to_matrix_scalars,
    rotvec_from_quat_scalars,
)
from .trig import cos_sin

# Hot-path note: in compiled code each array handed to a helper (or a view taken of one)
# costs atomic reference-count updates, which dominate at these sizes; so the helpers below
# take and return scalars only, and `forward_kinematics` indexes its arrays directly.


@njit(cache=True)
def _axis_angle_entries(x: float, y: float, z: float,
                        angle: float) -> tuple[float, float, float, float, float, float,
                                               float, float, float]:
    """Row-major entries of Rot((x, y, z), angle) (Rodrigues)."""
    c, s = cos_sin(angle)
    t = 1.0 - c
    return (c + x * x * t, x * y * t - z * s, x * z * t + y * s,
            y * x * t + z * s, c + y * y * t, y * z * t - x * s,
            z * x * t - y * s, z * y * t + x * s, c + z * z * t)


@njit(cache=True, inline="always")
def _turn_about_coordinate_axis(world: np.ndarray, j: int, x: float, y: float, z: float,
                                angle: float) -> bool:
    """World[j, :3, :3] <- world[j, :3, :3] @ Rot(axis, angle) for an axis of +-x, +-y, +-z.

    Two columns turn, one stays. Returns False, and does nothing, for any other axis.
    """
    if x == 0.0 and y == 0.0:
        a, b, sign = 0, 1, z
    elif y == 0.0 and z == 0.0:
        a, b, sign = 1, 2, x
    elif x == 0.0 and z == 0.0:
        a, b, sign = 2, 0, y
    else:
        return False
    if sign != 1.0 and sign != -1.0:
        return False
    c, s = cos_sin(angle)
    s *= sign
    for r in range(3):
        ua, ub = world[j, r, a], world[j, r, b]
        world[j, r, a] = c * ua + s * ub
        world[j, r, b] = c * ub - s * ua
    return True


@njit(cache=True, inline="always")
def _multiply_right(frame: np.ndarray, m: np.ndarray) -> None:
    """Frame <- frame @ m for rigid 4x4 transforms, in place (bottom row kept 0 0 0 1)."""
    for i in range(3):
        a0, a1, a2, a3 = frame[i, 0], frame[i, 1], frame[i, 2], frame[i, 3]
        for k in range(4):
            frame[i, k] = a0 * m[0, k] + a1 * m[1, k] + a2 * m[2, k]
        frame[i, 3] += a3


@njit(cache=True)
def _custom_joint(world: np.ndarray, j: int, p: int, joint_int: np.ndarray,
                  prim_int: np.ndarray, custom_m: np.ndarray, custom_dm: np.ndarray,
                  col_axis: np.ndarray, col_point: np.ndarray) -> None:
    """Apply custom primitive p to world[j] and write its columns (if derivatives given)."""
    frame = world[j]
    col = prim_int[p, 2]
    before = frame.copy()
    _multiply_right(frame, custom_m[prim_int[p, 3]])
    if custom_dm.shape[0] > 0:
        _custom_columns(before, frame, custom_dm[prim_int[p, 4]:], col, joint_int[j, 4] - col,
                        col_axis, col_point)


@njit(cache=True)
def forward_kinematics(
    q: np.ndarray,
    joint_int: np.ndarray,
    origin: np.ndarray,
    prim_int: np.ndarray,
    prim_flt: np.ndarray,
    custom_m: np.ndarray,
    custom_dm: np.ndarray,
    world: np.ndarray,
    col_axis: np.ndarray,
    col_point: np.ndarray,
) -> None:
    """World transforms of all joints and the world geometry of every Jacobian column.

    Args:
        q: (nq,) configuration.
        joint_int, origin, prim_int, prim_flt: the flattened model (module docstring).
        custom_m: (ncustom, 4, 4) local transforms of custom joints at q.
        custom_dm: (ncustom_dofs, 4, 4) their derivatives per DOF (may be empty: no columns).
        world: (nj, 4, 4) output, world transform of each joint frame.
        col_axis, col_point: (nc, 3) outputs, see the module docstring.
    """
    nj = joint_int.shape[0]
    for j in range(nj):
        parent = joint_int[j, 0]
        if parent < 0:
            for i in range(4):
                for k in range(4):
                    world[j, i, k] = origin[j, i, k]
        else:  # world[j] = world[parent] @ origin[j]
            for i in range(3):
                a0, a1, a2 = world[parent, i, 0], world[parent, i, 1], world[parent, i, 2]
                for k in range(4):
                    world[j, i, k] = (a0 * origin[j, 0, k] + a1 * origin[j, 1, k]
                                      + a2 * origin[j, 2, k])
                world[j, i, 3] += world[parent, i, 3]
            for k in range(4):
                world[j, 3, k] = world[parent, 3, k]
        for p in range(joint_int[j, 1], joint_int[j, 2]):
            kind = prim_int[p, 0]
            qi = prim_int[p, 1]
            col = prim_int[p, 2]
            if kind == ROTATION or kind == TRANSLATION:
                x, y, z = prim_flt[p, 0], prim_flt[p, 1], prim_flt[p, 2]
                value = prim_flt[p, 3] * q[qi] + prim_flt[p, 4]
                for r in range(3):
                    col_axis[col, r] = (world[j, r, 0] * x + world[j, r, 1] * y
                                        + world[j, r, 2] * z)
                    col_point[col, r] = world[j, r, 3]
                if kind == ROTATION:
                    if _turn_about_coordinate_axis(world, j, x, y, z, value):
                        continue
                    rot = _axis_angle_entries(x, y, z, value)
                else:
                    rot = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
                    for r in range(3):
                        world[j, r, 3] += col_axis[col, r] * value
            elif kind == QUATERNION:
                rot = quat_to_matrix_scalars(q[qi], q[qi + 1], q[qi + 2], q[qi + 3])
            else:
                _custom_joint(world, j, p, joint_int, prim_int, custom_m, custom_dm, col_axis,
                              col_point)
                continue
            if kind != TRANSLATION:  # world[j, :3, :3] <- world[j, :3, :3] @ rot
                for i in range(3):
                    a0, a1, a2 = world[j, i, 0], world[j, i, 1], world[j, i, 2]
                    world[j, i, 0] = a0 * rot[0] + a1 * rot[3] + a2 * rot[6]
                    world[j, i, 1] = a0 * rot[1] + a1 * rot[4] + a2 * rot[7]
                    world[j, i, 2] = a0 * rot[2] + a1 * rot[5] + a2 * rot[8]
            if kind == QUATERNION:
                for k in range(3):
                    for r in range(3):
                        col_axis[col + k, r] = world[j, r, k]
                        col_point[col + k, r] = world[j, r, 3]


@njit(cache=True)
def _custom_columns(
    before: np.ndarray,
    after: np.ndarray,
    custom_dm: np.ndarray,
    col: int,
    count: int,
    col_axis: np.ndarray,
    col_point: np.ndarray,
) -> None:
    """World twists of a custom joint's DOFs: [W] = (before @ dM) @ after^-1.

    `custom_dm` starts at this joint's first derivative matrix; `count` DOFs from column `col`.
    """
    for k in range(count):
        dm = custom_dm[k]
        dw = np.zeros((3, 4))
        for i in range(3):
            for c in range(4):
                dw[i, c] = (before[i, 0] * dm[0, c] + before[i, 1] * dm[1, c]
                            + before[i, 2] * dm[2, c] + before[i, 3] * dm[3, c])
        # Omega = dR @ R^T (skew), v = dp - Omega @ p
        omega = np.zeros((3, 3))
        for i in range(3):
            for c in range(3):
                omega[i, c] = (dw[i, 0] * after[c, 0] + dw[i, 1] * after[c, 1]
                               + dw[i, 2] * after[c, 2])
        w0 = 0.5 * (omega[2, 1] - omega[1, 2])
        w1 = 0.5 * (omega[0, 2] - omega[2, 0])
        w2 = 0.5 * (omega[1, 0] - omega[0, 1])
        px, py, pz = after[0, 3], after[1, 3], after[2, 3]
        col_axis[col + k, 0] = w0
        col_axis[col + k, 1] = w1
        col_axis[col + k, 2] = w2
        col_point[col + k, 0] = dw[0, 3] - (w1 * pz - w2 * py)
        col_point[col + k, 1] = dw[1, 3] - (w2 * px - w0 * pz)
        col_point[col + k, 2] = dw[2, 3] - (w0 * py - w1 * px)


@njit(cache=True)
def jacobian(
    joint_int: np.ndarray,
    col_int: np.ndarray,
    col_mult: np.ndarray,
    col_axis: np.ndarray,
    col_point: np.ndarray,
    frame: int,
    point: np.ndarray,
    out: np.ndarray,
) -> None:
    """Geometric Jacobian (6, nv) of a world `point` (3,) carried by joint `frame`, into `out`.

    Rows 0-2 are linear velocity, rows 3-5 angular velocity, both in the world frame. Only
    columns of `frame` and its ancestors are non-zero.
    """
    jacobian_at(joint_int, col_int, col_mult, col_axis, col_point, frame, point[0], point[1],
                point[2], out)


@njit(cache=True)
def jacobian_at(
    joint_int: np.ndarray,
    col_int: np.ndarray,
    col_mult: np.ndarray,
    col_axis: np.ndarray,
    col_point: np.ndarray,
    frame: int,
    px: float,
    py: float,
    pz: float,
    out: np.ndarray,
) -> None:
    """`jacobian` of the world point (px, py, pz), given as scalars (no array needed)."""
    jacobian_rows_at(joint_int, col_int, col_mult, col_axis, col_point, frame, px, py, pz, 1.0,
                     out, 0, 3)


@njit(cache=True, inline="always")
def jacobian_rows_at(
    joint_int: np.ndarray,
    col_int: np.ndarray,
    col_mult: np.ndarray,
    col_axis: np.ndarray,
    col_point: np.ndarray,
    frame: int,
    px: float,
    py: float,
    pz: float,
    weight: float,
    out: np.ndarray,
    linear_row: int,
    angular_row: int,
) -> None:
    """`jacobian_at` times `weight`, written into the rows of a stacked Jacobian.

    Its linear rows go to out[linear_row:linear_row + 3], its angular rows to
    out[angular_row:angular_row + 3] (a row of -1: left out); in place, with no (6, nv)
    scratch.
    """
    nv = out.shape[1]
    for start in (linear_row, angular_row):
        if start >= 0:
            for r in range(3):
                for v in range(nv):
                    out[start + r, v] = 0.0
    j = frame
    while j >= 0:
        for c in range(joint_int[j, 3], joint_int[j, 4]):
            kind = col_int[c, 0]
            v = col_int[c, 1]
            m = weight * col_mult[c]
            a0, a1, a2 = col_axis[c, 0], col_axis[c, 1], col_axis[c, 2]
            if kind == TRANSLATION:
                if linear_row >= 0:
                    out[linear_row, v] += m * a0
                    out[linear_row + 1, v] += m * a1
                    out[linear_row + 2, v] += m * a2
                continue
            if linear_row >= 0:
                if kind == ROTATION:
                    d0 = px - col_point[c, 0]
                    d1 = py - col_point[c, 1]
                    d2 = pz - col_point[c, 2]
                    l0, l1, l2 = a1 * d2 - a2 * d1, a2 * d0 - a0 * d2, a0 * d1 - a1 * d0
                else:
                    l0 = col_point[c, 0] + a1 * pz - a2 * py
                    l1 = col_point[c, 1] + a2 * px - a0 * pz
                    l2 = col_point[c, 2] + a0 * py - a1 * px
                out[linear_row, v] += m * l0
                out[linear_row + 1, v] += m * l1
                out[linear_row + 2, v] += m * l2
            if angular_row >= 0:
                out[angular_row, v] += m * a0
                out[angular_row + 1, v] += m * a1
                out[angular_row + 2, v] += m * a2
        j = joint_int[j, 0]


@njit(cache=True)
def integrate(
    q: np.ndarray,
    dv: np.ndarray,
    scalar_q: np.ndarray,
    scalar_v: np.ndarray,
    quat_q: np.ndarray,
    quat_v: np.ndarray,
    out: np.ndarray,
) -> None:
    """Out = q "+" dv: scalars add, quaternions compose with exp of a body-frame rotation."""
    for i in range(q.shape[0]):
        out[i] = q[i]
    for i in range(scalar_q.shape[0]):
        out[scalar_q[i]] += dv[scalar_v[i]]
    for i in range(quat_q.shape[0]):
        qi = quat_q[i]
        vi = quat_v[i]
        s0, s1, s2, s3 = quat_from_rotvec_scalars(dv[vi], dv[vi + 1], dv[vi + 2])
        new = quat_multiply_scalars(q[qi], q[qi + 1], q[qi + 2], q[qi + 3], s0, s1, s2, s3)
        norm = np.sqrt(new[0] ** 2 + new[1] ** 2 + new[2] ** 2 + new[3] ** 2)
        for k in range(4):
            out[qi + k] = new[k] / norm


@njit(cache=True)
def difference(
    q1: np.ndarray,
    q0: np.ndarray,
    scalar_q: np.ndarray,
    scalar_v: np.ndarray,
    quat_q: np.ndarray,
    quat_v: np.ndarray,
    out: np.ndarray,
) -> None:
    """Out = q1 "-" q0: integrate(q0, out) equals q1 (quaternions up to sign)."""
    for i in range(scalar_q.shape[0]):
        out[scalar_v[i]] = q1[scalar_q[i]] - q0[scalar_q[i]]
    for i in range(quat_q.shape[0]):
        qi = quat_q[i]
        vi = quat_v[i]
        a0, a1, a2, a3 = q0[qi], q0[qi + 1], q0[qi + 2], q0[qi + 3]
        norm = np.sqrt(a0 ** 2 + a1 ** 2 + a2 ** 2 + a3 ** 2)
        turn = quat_multiply_scalars(a0 / norm, -a1 / norm, -a2 / norm, -a3 / norm, q1[qi],
                                     q1[qi + 1], q1[qi + 2], q1[qi + 3])
        out[vi], out[vi + 1], out[vi + 2] = rotvec_from_quat_scalars(*turn)
