"""Scalar rotation math, compiled: quaternions (w, x, y, z), rotation vectors, 3x3 matrices.

These are the single implementation of rotation conversions; `iksolve.geometry` wraps them
with input checks and batching. Also the pieces the coordinate-step families share: the
best in-limit angle of a hinge (`in_limit_angle`, `nearest_angle`) and the best-fit
rotation of vector pairs (`best_rotation`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_SMALL_ANGLE = 1e-8


@njit(cache=True)
def axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by `angle` [rad] about the unit `axis` (3,) (Rodrigues); returns (3, 3)."""
    x, y, z = axis[0], axis[1], axis[2]
    c = np.cos(angle)
    s = np.sin(angle)
    t = 1.0 - c
    out = np.empty((3, 3))
    out[0, 0] = c + x * x * t
    out[0, 1] = x * y * t - z * s
    out[0, 2] = x * z * t + y * s
    out[1, 0] = y * x * t + z * s
    out[1, 1] = c + y * y * t
    out[1, 2] = y * z * t - x * s
    out[2, 0] = z * x * t - y * s
    out[2, 1] = z * y * t + x * s
    out[2, 2] = c + z * z * t
    return out


# The ``*_scalars`` functions below take and return plain floats (tuples), so compiled
# callers in hot loops pay no array allocation; the array functions wrap them.


@njit(cache=True)
def quat_to_matrix_scalars(qw: float, qx: float, qy: float,
                           qz: float) -> tuple[float, float, float, float, float, float,
                                               float, float, float]:
    """Row-major entries of the rotation matrix of the quaternion (qw, qx, qy, qz)."""
    n = np.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    w, x, y, z = qw / n, qx / n, qy / n, qz / n
    return (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
            2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
            2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))


@njit(cache=True)
def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of the quaternion `q` (4,) = (w, x, y, z), normalised first."""
    entries = quat_to_matrix_scalars(q[0], q[1], q[2], q[3])
    out = np.empty((3, 3))
    for i in range(3):
        for k in range(3):
            out[i, k] = entries[3 * i + k]
    return out


@njit(cache=True)
def quat_multiply_scalars(a0: float, a1: float, a2: float, a3: float, b0: float, b1: float,
                          b2: float, b3: float) -> tuple[float, float, float, float]:
    """Hamilton product a * b of two (w, x, y, z) quaternions given as scalars."""
    return (a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0)


@njit(cache=True)
def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of two (w, x, y, z) quaternions; returns (4,)."""
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = quat_multiply_scalars(a[0], a[1], a[2], a[3], b[0], b[1],
                                                           b[2], b[3])
    return out


@njit(cache=True)
def quat_from_rotvec_scalars(v0: float, v1: float,
                             v2: float) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of the rotation vector (v0, v1, v2) [rad]."""
    angle = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if angle < _SMALL_ANGLE:
        # sin(a/2)/a ~ 1/2 - a^2/48
        k = 0.5 - angle * angle / 48.0
        w = 1.0 - angle * angle / 8.0
    else:
        k = np.sin(0.5 * angle) / angle
        w = np.cos(0.5 * angle)
    return w, v0 * k, v1 * k, v2 * k


@njit(cache=True)
def quat_from_rotvec(v: np.ndarray) -> np.ndarray:
    """Unit quaternion (4,) of the rotation vector `v` (3,) (axis times angle [rad])."""
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = quat_from_rotvec_scalars(v[0], v[1], v[2])
    return out


@njit(cache=True)
def rotvec_from_quat_scalars(qw: float, qx: float, qy: float,
                             qz: float) -> tuple[float, float, float]:
    """Rotation vector of the quaternion (qw, qx, qy, qz), angle in [0, pi] (shortest way)."""
    n = np.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    w, x, y, z = qw / n, qx / n, qy / n, qz / n
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = np.sqrt(x * x + y * y + z * z)
    if s < _SMALL_ANGLE:
        k = 2.0 / w  # angle/sin(angle/2) ~ 2 for tiny angles
    else:
        k = 2.0 * np.arctan2(s, w) / s
    return x * k, y * k, z * k


@njit(cache=True)
def rotvec_from_quat(q: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of the quaternion `q` (4,), angle in [0, pi] (shortest way)."""
    out = np.empty(3)
    out[0], out[1], out[2] = rotvec_from_quat_scalars(q[0], q[1], q[2], q[3])
    return out


@njit(cache=True)
def matrix_to_quat_scalars(r00: float, r01: float, r02: float, r10: float, r11: float,
                           r12: float, r20: float, r21: float,
                           r22: float) -> tuple[float, float, float, float]:
    """Unit quaternion (w >= 0) of a rotation matrix given row-major (Shepperd's method)."""
    trace = r00 + r11 + r22
    if trace > r00 and trace > r11 and trace > r22:
        s = 2.0 * np.sqrt(1.0 + trace)
        w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif r00 > r11 and r00 > r22:
        s = 2.0 * np.sqrt(1.0 + r00 - r11 - r22)
        w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    elif r11 > r22:
        s = 2.0 * np.sqrt(1.0 + r11 - r00 - r22)
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    else:
        s = 2.0 * np.sqrt(1.0 + r22 - r00 - r11)
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    if w < 0.0:
        w, x, y, z = w * -1.0, x * -1.0, y * -1.0, z * -1.0
    n = np.sqrt(w * w + x * x + y * y + z * z)
    return w / n, x / n, y / n, z / n


@njit(cache=True)
def matrix_to_quat(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (4,) with w >= 0 of the rotation matrix `r` (3, 3) (Shepperd's method)."""
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = matrix_to_quat_scalars(
        r[0, 0], r[0, 1], r[0, 2], r[1, 0], r[1, 1], r[1, 2], r[2, 0], r[2, 1], r[2, 2])
    return out


@njit(cache=True)
def rotvec_from_matrix_scalars(r00: float, r01: float, r02: float, r10: float, r11: float,
                               r12: float, r20: float, r21: float,
                               r22: float) -> tuple[float, float, float]:
    """Rotation vector of a rotation matrix given row-major."""
    w, x, y, z = matrix_to_quat_scalars(r00, r01, r02, r10, r11, r12, r20, r21, r22)
    return rotvec_from_quat_scalars(w, x, y, z)


@njit(cache=True)
def rotvec_from_matrix(r: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of the rotation matrix `r` (3, 3)."""
    out = np.empty(3)
    out[0], out[1], out[2] = rotvec_from_matrix_scalars(
        r[0, 0], r[0, 1], r[0, 2], r[1, 0], r[1, 1], r[1, 2], r[2, 0], r[2, 1], r[2, 2])
    return out


@njit(cache=True)
def matrix_from_rotvec(v: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of the rotation vector `v` (3,)."""
    return quat_to_matrix(quat_from_rotvec(v))


_TWO_PI = 2.0 * np.pi


@njit(cache=True)
def in_limit_angle(current: float, wanted: float, lower: float, upper: float) -> float:
    """The representative ``wanted + 2*pi*k`` within the limits nearest `current`; NaN if none."""
    k0 = round((current - wanted) / _TWO_PI)
    best, found = np.nan, False
    for k in (0, -1, 1):
        candidate = wanted + _TWO_PI * (k0 + k)
        if lower <= candidate <= upper and (not found or
                                            abs(candidate - current) < abs(best - current)):
            best, found = candidate, True
    return best


@njit(cache=True)
def nearest_angle(current: float, wanted: float, lower: float, upper: float) -> float:
    """The in-limit angle best for a cost ``-cos(angle - wanted)``, moving least from current.

    A representative ``wanted + 2*pi*k`` within the limits if there is one (`in_limit_angle`),
    otherwise the limit closest to `wanted` around the circle.
    """
    inside = in_limit_angle(current, wanted, lower, upper)
    if not np.isnan(inside):
        return inside
    return lower if np.cos(lower - wanted) >= np.cos(upper - wanted) else upper


_KABSCH_BIAS = 1e-10  # fraction of the pairs' scale added toward the identity (shortest arc)


@njit(cache=True)
def best_rotation(corr: np.ndarray) -> np.ndarray:
    """The rotation (3, 3) minimising ``sum w |R a - b|^2`` for pairs with ``corr = sum w a b^T``.

    Weighted Kabsch by SVD; a tiny pull toward the identity picks the smallest such rotation
    when the pairs leave it undetermined (one pair, or parallel vectors): the shortest arc.
    """
    bias = _KABSCH_BIAS * np.sqrt(np.sum(corr * corr))
    u, _, vt = np.linalg.svd(np.ascontiguousarray(corr.T) + bias * np.eye(3))
    if np.linalg.det(u @ vt) < 0.0:
        u[:, 2] = -u[:, 2]
    return u @ vt
