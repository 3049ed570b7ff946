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
from .rotation import quat_from_rotvec, quat_multiply, quat_to_matrix, rotvec_from_quat


@njit(cache=True, inline="always")
def _rotate_right(frame: np.ndarray, axis: np.ndarray, angle: float) -> None:
    """frame[:3, :3] <- frame[:3, :3] @ Rot(axis, angle), in place."""
    x, y, z = axis[0], axis[1], axis[2]
    c = np.cos(angle)
    s = np.sin(angle)
    t = 1.0 - c
    r00 = c + x * x * t
    r01 = x * y * t - z * s
    r02 = x * z * t + y * s
    r10 = y * x * t + z * s
    r11 = c + y * y * t
    r12 = y * z * t - x * s
    r20 = z * x * t - y * s
    r21 = z * y * t + x * s
    r22 = c + z * z * t
    for i in range(3):
        a0, a1, a2 = frame[i, 0], frame[i, 1], frame[i, 2]
        frame[i, 0] = a0 * r00 + a1 * r10 + a2 * r20
        frame[i, 1] = a0 * r01 + a1 * r11 + a2 * r21
        frame[i, 2] = a0 * r02 + a1 * r12 + a2 * r22


@njit(cache=True, inline="always")
def _multiply_right(frame: np.ndarray, m: np.ndarray) -> None:
    """Frame <- frame @ m for rigid 4x4 transforms, in place (bottom row kept 0 0 0 1)."""
    for i in range(3):
        a0, a1, a2, a3 = frame[i, 0], frame[i, 1], frame[i, 2], frame[i, 3]
        for k in range(4):
            frame[i, k] = a0 * m[0, k] + a1 * m[1, k] + a2 * m[2, k]
        frame[i, 3] += a3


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
        frame = world[j]
        parent = joint_int[j, 0]
        if parent < 0:
            frame[:, :] = origin[j]
        else:
            frame[:, :] = world[parent]
            _multiply_right(frame, origin[j])
        for p in range(joint_int[j, 1], joint_int[j, 2]):
            kind = prim_int[p, 0]
            qi = prim_int[p, 1]
            col = prim_int[p, 2]
            axis = prim_flt[p, 0:3]
            if kind == ROTATION or kind == TRANSLATION:
                value = prim_flt[p, 3] * q[qi] + prim_flt[p, 4]
                for r in range(3):
                    col_axis[col, r] = (frame[r, 0] * axis[0] + frame[r, 1] * axis[1]
                                        + frame[r, 2] * axis[2])
                    col_point[col, r] = frame[r, 3]
                if kind == ROTATION:
                    _rotate_right(frame, axis, value)
                else:
                    for r in range(3):
                        frame[r, 3] += col_axis[col, r] * value
            elif kind == QUATERNION:
                rot = quat_to_matrix(q[qi:qi + 4])
                for i in range(3):
                    a0, a1, a2 = frame[i, 0], frame[i, 1], frame[i, 2]
                    for k in range(3):
                        frame[i, k] = a0 * rot[0, k] + a1 * rot[1, k] + a2 * rot[2, k]
                for k in range(3):
                    for r in range(3):
                        col_axis[col + k, r] = frame[r, k]
                        col_point[col + k, r] = frame[r, 3]
            else:
                ci = prim_int[p, 3]
                before = frame.copy()
                _multiply_right(frame, custom_m[ci])
                if custom_dm.shape[0] > 0:
                    _custom_columns(before, frame, custom_dm[prim_int[p, 4]:], col,
                                    joint_int[j, 4] - col, col_axis, col_point)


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
    out[:, :] = 0.0
    j = frame
    while j >= 0:
        for c in range(joint_int[j, 3], joint_int[j, 4]):
            kind = col_int[c, 0]
            v = col_int[c, 1]
            m = col_mult[c]
            a0, a1, a2 = col_axis[c, 0], col_axis[c, 1], col_axis[c, 2]
            if kind == TRANSLATION:
                out[0, v] += m * a0
                out[1, v] += m * a1
                out[2, v] += m * a2
                continue
            if kind == ROTATION:
                d0 = point[0] - col_point[c, 0]
                d1 = point[1] - col_point[c, 1]
                d2 = point[2] - col_point[c, 2]
                l0, l1, l2 = a1 * d2 - a2 * d1, a2 * d0 - a0 * d2, a0 * d1 - a1 * d0
            else:
                l0 = col_point[c, 0] + a1 * point[2] - a2 * point[1]
                l1 = col_point[c, 1] + a2 * point[0] - a0 * point[2]
                l2 = col_point[c, 2] + a0 * point[1] - a1 * point[0]
            out[0, v] += m * l0
            out[1, v] += m * l1
            out[2, v] += m * l2
            out[3, v] += m * a0
            out[4, v] += m * a1
            out[5, v] += m * a2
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
    out[:] = q
    for i in range(scalar_q.shape[0]):
        out[scalar_q[i]] += dv[scalar_v[i]]
    for i in range(quat_q.shape[0]):
        qi = quat_q[i]
        vi = quat_v[i]
        step = quat_from_rotvec(dv[vi:vi + 3])
        new = quat_multiply(q[qi:qi + 4], step)
        norm = np.sqrt(new[0] ** 2 + new[1] ** 2 + new[2] ** 2 + new[3] ** 2)
        out[qi:qi + 4] = new / norm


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
    conj = np.empty(4)
    for i in range(quat_q.shape[0]):
        qi = quat_q[i]
        vi = quat_v[i]
        a = q0[qi:qi + 4]
        norm = np.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2 + a[3] ** 2)
        conj[0] = a[0] / norm
        conj[1:] = -a[1:] / norm
        out[vi:vi + 3] = rotvec_from_quat(quat_multiply(conj, q1[qi:qi + 4]))
