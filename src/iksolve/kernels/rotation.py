"""Scalar rotation math, compiled: quaternions (w, x, y, z), rotation vectors, 3x3 matrices.

These are the single implementation of rotation conversions; `iksolve.geometry` wraps them
with input checks and batching.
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


@njit(cache=True)
def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of the quaternion `q` (4,) = (w, x, y, z), normalised first."""
    n = np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    w, x, y, z = q[0] / n, q[1] / n, q[2] / n, q[3] / n
    out = np.empty((3, 3))
    out[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[0, 1] = 2.0 * (x * y - w * z)
    out[0, 2] = 2.0 * (x * z + w * y)
    out[1, 0] = 2.0 * (x * y + w * z)
    out[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[1, 2] = 2.0 * (y * z - w * x)
    out[2, 0] = 2.0 * (x * z - w * y)
    out[2, 1] = 2.0 * (y * z + w * x)
    out[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return out


@njit(cache=True)
def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of two (w, x, y, z) quaternions; returns (4,)."""
    out = np.empty(4)
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]
    return out


@njit(cache=True)
def quat_from_rotvec(v: np.ndarray) -> np.ndarray:
    """Unit quaternion (4,) of the rotation vector `v` (3,) (axis times angle [rad])."""
    angle = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    out = np.empty(4)
    if angle < _SMALL_ANGLE:
        # sin(a/2)/a ~ 1/2 - a^2/48
        k = 0.5 - angle * angle / 48.0
        out[0] = 1.0 - angle * angle / 8.0
    else:
        k = np.sin(0.5 * angle) / angle
        out[0] = np.cos(0.5 * angle)
    out[1] = v[0] * k
    out[2] = v[1] * k
    out[3] = v[2] * k
    return out


@njit(cache=True)
def rotvec_from_quat(q: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of the quaternion `q` (4,), angle in [0, pi] (shortest way)."""
    n = np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    w, x, y, z = q[0] / n, q[1] / n, q[2] / n, q[3] / n
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = np.sqrt(x * x + y * y + z * z)
    out = np.empty(3)
    if s < _SMALL_ANGLE:
        k = 2.0 / w  # angle/sin(angle/2) ~ 2 for tiny angles
    else:
        k = 2.0 * np.arctan2(s, w) / s
    out[0] = x * k
    out[1] = y * k
    out[2] = z * k
    return out


@njit(cache=True)
def matrix_to_quat(r: np.ndarray) -> np.ndarray:
    """Unit quaternion (4,) with w >= 0 of the rotation matrix `r` (3, 3) (Shepperd's method)."""
    out = np.empty(4)
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    if trace > r[0, 0] and trace > r[1, 1] and trace > r[2, 2]:
        s = 2.0 * np.sqrt(1.0 + trace)
        out[0] = 0.25 * s
        out[1] = (r[2, 1] - r[1, 2]) / s
        out[2] = (r[0, 2] - r[2, 0]) / s
        out[3] = (r[1, 0] - r[0, 1]) / s
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        out[0] = (r[2, 1] - r[1, 2]) / s
        out[1] = 0.25 * s
        out[2] = (r[0, 1] + r[1, 0]) / s
        out[3] = (r[0, 2] + r[2, 0]) / s
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        out[0] = (r[0, 2] - r[2, 0]) / s
        out[1] = (r[0, 1] + r[1, 0]) / s
        out[2] = 0.25 * s
        out[3] = (r[1, 2] + r[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        out[0] = (r[1, 0] - r[0, 1]) / s
        out[1] = (r[0, 2] + r[2, 0]) / s
        out[2] = (r[1, 2] + r[2, 1]) / s
        out[3] = 0.25 * s
    if out[0] < 0.0:
        out *= -1.0
    n = np.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3])
    return out / n


@njit(cache=True)
def rotvec_from_matrix(r: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of the rotation matrix `r` (3, 3)."""
    return rotvec_from_quat(matrix_to_quat(r))


@njit(cache=True)
def matrix_from_rotvec(v: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of the rotation vector `v` (3,)."""
    return quat_to_matrix(quat_from_rotvec(v))
