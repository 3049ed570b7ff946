"""Validated vector and rotation helpers: planes, triangles, aiming, rotation conversions.

Conventions:
    * Quaternions are ``(w, x, y, z)`` (scalar first), Hamilton product, active rotations.
    * Rotation vectors are ``axis * angle`` with the angle in radians.
    * Rotation matrices act on column vectors: ``v_rotated = R @ v``.
    * Batched functions accept any leading batch shape, batch axes first: ``(*batch, 3)``,
      ``(*batch, 4)`` or ``(*batch, 3, 3)``; the result keeps the same batch shape.

Every function converts its inputs to float64 arrays, checks their shapes and finiteness and
raises :class:`iksolve.errors.InputError` (naming the offending argument) instead of ever
returning NaN. The rotation conversions themselves are the compiled kernels of
:mod:`iksolve.kernels.rotation`; this module only validates and batches.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from .errors import InputError
from .kernels.rotation import matrix_from_rotvec as _k_matrix_from_rotvec
from .kernels.rotation import matrix_to_quat as _k_matrix_to_quat
from .kernels.rotation import quat_from_rotvec as _k_quat_from_rotvec
from .kernels.rotation import quat_multiply as _k_quat_multiply
from .kernels.rotation import quat_to_matrix as _k_quat_to_matrix
from .kernels.rotation import rotvec_from_matrix as _k_rotvec_from_matrix
from .kernels.rotation import rotvec_from_quat as _k_rotvec_from_quat

__all__ = [
    "ROTATION_MATRIX_TOLERANCE",
    "align_axis_angle",
    "matrix_to_quat",
    "matrix_to_rotvec",
    "point_plane_distance",
    "quat_conjugate",
    "quat_multiply",
    "quat_to_matrix",
    "quat_to_rotvec",
    "rotvec_to_matrix",
    "rotvec_to_quat",
    "rpy_to_matrix",
    "skew",
    "triangle_area",
    "triangle_normal",
]

#: Largest accepted ``max |R^T R - I|`` for a matrix given to ``matrix_to_*``.
ROTATION_MATRIX_TOLERANCE = 1e-6

# Directions whose cross product is shorter than this (for unit inputs) count as parallel.
_PARALLEL_TOLERANCE = 1e-12
# A triangle whose doubled area is below this times its longest edge squared is degenerate.
_DEGENERATE_TOLERANCE = 1e-12


# --------------------------------------------------------------------------------------------
# input checking
# --------------------------------------------------------------------------------------------


def _shape_text(trailing: tuple[int, ...], batch: bool) -> str:
    inner = ", ".join(str(n) for n in trailing)
    if batch:
        return f"(..., {inner})"
    return f"({inner},)" if len(trailing) == 1 else f"({inner})"


def _as_float_array(
    value: ArrayLike, name: str, trailing: tuple[int, ...], *, batch: bool = True
) -> np.ndarray:
    """Convert `value` to a finite float64 array whose shape ends in `trailing`.

    Args:
        value: the user's argument (array-like of real numbers).
        name: the argument's name, used in error messages.
        trailing: required trailing shape, e.g. ``(3,)`` or ``(3, 3)``.
        batch: whether leading batch axes are allowed; if False the shape must be `trailing`.

    Returns:
        A C-contiguous float64 array (a copy when conversion was needed).

    Raises:
        InputError: if `value` is not numeric, has the wrong shape or holds NaN/inf.
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be an array of real numbers: {exc}") from None
    if arr.dtype.kind not in "iuf":
        raise InputError(f"{name} must be an array of real numbers, got dtype {arr.dtype}")
    ndim = len(trailing)
    shape_ok = arr.shape[-ndim:] == trailing if arr.ndim >= ndim else False
    if not shape_ok or (not batch and arr.ndim != ndim):
        raise InputError(
            f"{name} must have shape {_shape_text(trailing, batch)}, got shape {arr.shape}"
        )
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if not np.isfinite(arr).all():
        raise InputError(f"{name} must be finite (contains NaN or inf)")
    return arr


def _finite_result(out: np.ndarray, name: str) -> np.ndarray:
    """Return `out`, or raise InputError if finite inputs overflowed into inf/NaN."""
    if not np.isfinite(out).all():
        raise InputError(f"{name} is too large in magnitude: the result overflowed")
    return out


def _first_index(mask: np.ndarray) -> str:
    """Text like ``[2, 0]`` for the first True entry of `mask`, or ``""`` if 0-dimensional."""
    if mask.ndim == 0:
        return ""
    idx = np.unravel_index(int(np.argmax(mask)), mask.shape)
    return "[" + ", ".join(str(int(i)) for i in idx) + "]"


def _normalized(v: np.ndarray, name: str, what: str) -> np.ndarray:
    """Return unit vectors along the last axis of the finite `v`; zero rows raise InputError.

    The rows are first divided by their largest absolute entry, so neither tiny (underflow)
    nor huge (overflow) finite values produce NaN.
    """
    scale = np.max(np.abs(v), axis=-1, keepdims=True)
    zero = scale[..., 0] == 0.0
    if np.any(zero):
        raise InputError(f"{name}{_first_index(zero)} must be a non-zero {what}")
    u = v / scale
    return u / np.sqrt(np.sum(u * u, axis=-1, keepdims=True))


def _as_quat(value: ArrayLike, name: str) -> np.ndarray:
    """Return validated, normalised ``(*batch, 4)`` quaternions."""
    q = _as_float_array(value, name, (4,))
    return _normalized(q, name, "quaternion (w, x, y, z)")


def _as_rotation_matrix(value: ArrayLike, name: str) -> np.ndarray:
    """Return validated ``(*batch, 3, 3)`` rotation matrices (orthonormal, det +1)."""
    r = _as_float_array(value, name, (3, 3))
    rtr = np.swapaxes(r, -1, -2) @ r
    err = np.max(np.abs(rtr - np.eye(3)), axis=(-2, -1))
    bad = err > ROTATION_MATRIX_TOLERANCE
    if np.any(bad):
        where = _first_index(bad)
        worst = float(err[bad].max()) if bad.ndim else float(err)
        raise InputError(
            f"{name}{where} is not a rotation matrix: max |R^T R - I| = {worst:.3g} "
            f"exceeds {ROTATION_MATRIX_TOLERANCE:g}"
        )
    det = np.linalg.det(r)
    bad = det < 0.0
    if np.any(bad):
        where = _first_index(bad)
        raise InputError(
            f"{name}{where} is not a rotation matrix: its determinant is negative (a reflection)"
        )
    return r


# --------------------------------------------------------------------------------------------
# batched loops over the compiled kernels
# --------------------------------------------------------------------------------------------


@njit(cache=True)
def _loop_rotvec_to_matrix(v: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    out = np.empty((v.shape[0], 3, 3))
    for i in range(v.shape[0]):
        out[i] = _k_matrix_from_rotvec(v[i])
    return out


@njit(cache=True)
def _loop_matrix_to_rotvec(r: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    out = np.empty((r.shape[0], 3))
    for i in range(r.shape[0]):
        out[i] = _k_rotvec_from_matrix(r[i])
    return out


@njit(cache=True)
def _loop_rotvec_to_quat(v: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    out = np.empty((v.shape[0], 4))
    for i in range(v.shape[0]):
        out[i] = _k_quat_from_rotvec(v[i])
    return out


@njit(cache=True)
def _loop_quat_to_rotvec(q: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    out = np.empty((q.shape[0], 3))
    for i in range(q.shape[0]):
        out[i] = _k_rotvec_from_quat(q[i])
    return out


@njit(cache=True)
def _loop_quat_to_matrix(q: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    out = np.empty((q.shape[0], 3, 3))
    for i in range(q.shape[0]):
        out[i] = _k_quat_to_matrix(q[i])
    return out


@njit(cache=True)
def _loop_matrix_to_quat(r: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    out = np.empty((r.shape[0], 4))
    for i in range(r.shape[0]):
        out[i] = _k_matrix_to_quat(r[i])
    return out


@njit(cache=True)
def _loop_quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:  # pragma: no cover
    out = np.empty((a.shape[0], 4))
    for i in range(a.shape[0]):
        out[i] = _k_quat_multiply(a[i], b[i])
    return out


def _flat(arr: np.ndarray, trailing: tuple[int, ...]) -> np.ndarray:
    """View of `arr` with all batch axes merged into one leading axis (C-contiguous)."""
    return np.ascontiguousarray(arr.reshape((-1, *trailing)))


# --------------------------------------------------------------------------------------------
# rotation conversions
# --------------------------------------------------------------------------------------------


def rotvec_to_matrix(rotvec: ArrayLike) -> np.ndarray:
    """Convert rotation vectors to rotation matrices.

    Args:
        rotvec: ``(*batch, 3)`` rotation vectors, axis times angle [rad]; any angle is accepted.

    Returns:
        ``(*batch, 3, 3)`` rotation matrices (``R @ v`` rotates ``v``).

    Raises:
        InputError: if `rotvec` has the wrong shape, is not finite, or is so large (angle
            beyond ~1e154 rad) that the computation overflows.
    """
    v = _as_float_array(rotvec, "rotvec", (3,))
    out = _loop_rotvec_to_matrix(_flat(v, (3,)))
    return _finite_result(out, "rotvec").reshape((*v.shape[:-1], 3, 3))


def matrix_to_rotvec(matrix: ArrayLike) -> np.ndarray:
    """Convert rotation matrices to rotation vectors.

    Args:
        matrix: ``(*batch, 3, 3)`` rotation matrices, orthonormal to within
            :data:`ROTATION_MATRIX_TOLERANCE` with determinant +1.

    Returns:
        ``(*batch, 3)`` rotation vectors, axis times angle [rad], with angle in ``[0, pi]``.

    Raises:
        InputError: if `matrix` has the wrong shape, is not finite, or is not a rotation
            matrix (not orthonormal, or a reflection).
    """
    r = _as_rotation_matrix(matrix, "matrix")
    out = _loop_matrix_to_rotvec(_flat(r, (3, 3)))
    return _finite_result(out, "matrix").reshape((*r.shape[:-2], 3))


def rpy_to_matrix(rpy: ArrayLike) -> np.ndarray:
    """Convert URDF's fixed-axis roll-pitch-yaw angles to rotation matrices.

    Args:
        rpy: ``(*batch, 3)`` roll, pitch and yaw [rad], turns about the fixed x, y and z axes
            in that order.

    Returns:
        ``(*batch, 3, 3)`` rotation matrices ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``.

    Raises:
        InputError: if `rpy` has the wrong shape or is not finite.
    """
    angles = _as_float_array(rpy, "rpy", (3,))
    cr, cp, cy = np.moveaxis(np.cos(angles), -1, 0)
    sr, sp, sy = np.moveaxis(np.sin(angles), -1, 0)
    out = np.empty((*angles.shape[:-1], 3, 3))
    out[..., 0, 0] = cy * cp
    out[..., 0, 1] = cy * sp * sr - sy * cr
    out[..., 0, 2] = cy * sp * cr + sy * sr
    out[..., 1, 0] = sy * cp
    out[..., 1, 1] = sy * sp * sr + cy * cr
    out[..., 1, 2] = sy * sp * cr - cy * sr
    out[..., 2, 0] = -sp
    out[..., 2, 1] = cp * sr
    out[..., 2, 2] = cp * cr
    return out


def rotvec_to_quat(rotvec: ArrayLike) -> np.ndarray:
    """Convert rotation vectors to unit quaternions.

    Args:
        rotvec: ``(*batch, 3)`` rotation vectors, axis times angle [rad].

    Returns:
        ``(*batch, 4)`` unit quaternions ``(w, x, y, z)``. The sign follows the angle: an
        angle in ``[0, pi]`` gives ``w >= 0`` (no sign canonicalisation is applied).

    Raises:
        InputError: if `rotvec` has the wrong shape, is not finite, or overflows (angle beyond
            ~1e154 rad).
    """
    v = _as_float_array(rotvec, "rotvec", (3,))
    out = _loop_rotvec_to_quat(_flat(v, (3,)))
    return _finite_result(out, "rotvec").reshape((*v.shape[:-1], 4))


def quat_to_rotvec(quat: ArrayLike) -> np.ndarray:
    """Convert quaternions to rotation vectors (the shortest way round).

    Args:
        quat: ``(*batch, 4)`` quaternions ``(w, x, y, z)``; normalised before use.

    Returns:
        ``(*batch, 3)`` rotation vectors, axis times angle [rad], with angle in ``[0, pi]``.

    Raises:
        InputError: if `quat` has the wrong shape, is not finite, or is a zero quaternion.
    """
    q = _as_quat(quat, "quat")
    out = _loop_quat_to_rotvec(_flat(q, (4,)))
    return _finite_result(out, "quat").reshape((*q.shape[:-1], 3))


def quat_to_matrix(quat: ArrayLike) -> np.ndarray:
    """Convert quaternions to rotation matrices.

    Args:
        quat: ``(*batch, 4)`` quaternions ``(w, x, y, z)``; normalised before use.

    Returns:
        ``(*batch, 3, 3)`` rotation matrices.

    Raises:
        InputError: if `quat` has the wrong shape, is not finite, or is a zero quaternion.
    """
    q = _as_quat(quat, "quat")
    out = _loop_quat_to_matrix(_flat(q, (4,)))
    return _finite_result(out, "quat").reshape((*q.shape[:-1], 3, 3))


def matrix_to_quat(matrix: ArrayLike) -> np.ndarray:
    """Convert rotation matrices to unit quaternions.

    Args:
        matrix: ``(*batch, 3, 3)`` rotation matrices, orthonormal to within
            :data:`ROTATION_MATRIX_TOLERANCE` with determinant +1.

    Returns:
        ``(*batch, 4)`` unit quaternions ``(w, x, y, z)`` with ``w >= 0``.

    Raises:
        InputError: if `matrix` has the wrong shape, is not finite, or is not a rotation
            matrix (not orthonormal, or a reflection).
    """
    r = _as_rotation_matrix(matrix, "matrix")
    out = _loop_matrix_to_quat(_flat(r, (3, 3)))
    return _finite_result(out, "matrix").reshape((*r.shape[:-2], 4))


def quat_multiply(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Hamilton product ``a * b``: the rotation `b` followed by the rotation `a`.

    ``quat_to_matrix(quat_multiply(a, b)) == quat_to_matrix(a) @ quat_to_matrix(b)``.

    Args:
        a: ``(*batch_a, 4)`` quaternions ``(w, x, y, z)``; normalised before use.
        b: ``(*batch_b, 4)`` quaternions ``(w, x, y, z)``; normalised before use. The batch
            shapes of `a` and `b` are broadcast against each other.

    Returns:
        ``(*batch, 4)`` unit quaternions, ``batch`` the broadcast batch shape.

    Raises:
        InputError: if an argument has the wrong shape, is not finite or is a zero quaternion,
            or if the batch shapes do not broadcast.
    """
    qa = _as_quat(a, "a")
    qb = _as_quat(b, "b")
    try:
        qa, qb = np.broadcast_arrays(qa, qb)
    except ValueError:
        raise InputError(
            f"a and b batch shapes do not broadcast: {qa.shape[:-1]} and {qb.shape[:-1]}"
        ) from None
    out = _loop_quat_multiply(_flat(qa, (4,)), _flat(qb, (4,)))
    return _finite_result(out, "a").reshape(qa.shape)


def quat_conjugate(quat: ArrayLike) -> np.ndarray:
    """Conjugate of unit quaternions, i.e. the inverse rotations.

    Args:
        quat: ``(*batch, 4)`` quaternions ``(w, x, y, z)``; normalised before use.

    Returns:
        ``(*batch, 4)`` unit quaternions ``(w, -x, -y, -z)``.

    Raises:
        InputError: if `quat` has the wrong shape, is not finite, or is a zero quaternion.
    """
    q = _as_quat(quat, "quat")
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def skew(v: ArrayLike) -> np.ndarray:
    """Cross-product matrices: ``skew(v) @ w == np.cross(v, w)``.

    Args:
        v: ``(*batch, 3)`` vectors.

    Returns:
        ``(*batch, 3, 3)`` skew-symmetric matrices
        ``[[0, -z, y], [z, 0, -x], [-y, x, 0]]``.

    Raises:
        InputError: if `v` has the wrong shape or is not finite.
    """
    a = _as_float_array(v, "v", (3,))
    x, y, z = a[..., 0], a[..., 1], a[..., 2]
    out = np.zeros((*a.shape[:-1], 3, 3))
    out[..., 0, 1] = -z
    out[..., 0, 2] = y
    out[..., 1, 0] = z
    out[..., 1, 2] = -x
    out[..., 2, 0] = -y
    out[..., 2, 1] = x
    return out


# --------------------------------------------------------------------------------------------
# planes, triangles, aiming
# --------------------------------------------------------------------------------------------


def point_plane_distance(
    point: ArrayLike, plane_point: ArrayLike, plane_normal: ArrayLike
) -> float | np.ndarray:
    """Signed distance of points to a plane.

    Positive on the side `plane_normal` points to. Units are those of the inputs.

    Args:
        point: ``(3,)`` point or ``(*batch, 3)`` points, e.g. ``(N, 3)``.
        plane_point: ``(3,)`` any point on the plane.
        plane_normal: ``(3,)`` plane normal; need not be unit length, must be non-zero.

    Returns:
        A float for a single ``(3,)`` point, else a ``(*batch,)`` array of distances.

    Raises:
        InputError: if an argument has the wrong shape or is not finite, if `plane_normal`
            is zero, or if the values are so large that the result overflows.
    """
    p = _as_float_array(point, "point", (3,))
    p0 = _as_float_array(plane_point, "plane_point", (3,), batch=False)
    n = _as_float_array(plane_normal, "plane_normal", (3,), batch=False)
    unit = _normalized(n, "plane_normal", "3-vector")
    with np.errstate(over="ignore", invalid="ignore"):
        dist = (p - p0) @ unit
    dist = _finite_result(dist, "point")
    if p.ndim == 1:
        return float(dist)
    return dist


def _triangle_edges(a: ArrayLike, b: ArrayLike, c: ArrayLike) -> tuple[np.ndarray, ...]:
    pa = _as_float_array(a, "a", (3,), batch=False)
    pb = _as_float_array(b, "b", (3,), batch=False)
    pc = _as_float_array(c, "c", (3,), batch=False)
    with np.errstate(over="ignore", invalid="ignore"):
        edges = (pb - pa, pc - pa, pc - pb)
    for e in edges:
        _finite_result(e, "a, b, c")
    return edges


def triangle_area(a: ArrayLike, b: ArrayLike, c: ArrayLike) -> float:
    """Area of the triangle with corners `a`, `b`, `c` (zero for a degenerate triangle).

    Args:
        a: ``(3,)`` first corner.
        b: ``(3,)`` second corner.
        c: ``(3,)`` third corner.

    Returns:
        ``0.5 * |(b - a) x (c - a)|``, in squared input units.

    Raises:
        InputError: if a corner has the wrong shape or is not finite, or the coordinates are
            so large that the result overflows.
    """
    ab, ac, _ = _triangle_edges(a, b, c)
    scale = max(np.max(np.abs(ab)), np.max(np.abs(ac)))
    if scale == 0.0:
        return 0.0
    cr = np.cross(ab / scale, ac / scale)
    with np.errstate(over="ignore"):
        area = float(0.5 * np.sqrt(cr @ cr) * scale * scale)
    if not np.isfinite(area):
        raise InputError("a, b, c are too large in magnitude: the area overflowed")
    return area


def triangle_normal(a: ArrayLike, b: ArrayLike, c: ArrayLike) -> np.ndarray:
    """Return the unit normal of the triangle ``a -> b -> c`` (right-hand rule).

    The normal points towards the viewer who sees ``a, b, c`` counter-clockwise.

    Args:
        a: ``(3,)`` first corner.
        b: ``(3,)`` second corner.
        c: ``(3,)`` third corner.

    Returns:
        ``(3,)`` unit vector along ``(b - a) x (c - a)``.

    Raises:
        InputError: if a corner has the wrong shape or is not finite, or if the triangle is
            degenerate: its doubled area is at most 1e-12 times its longest edge squared
            (coincident or collinear corners).
    """
    ab, ac, bc = _triangle_edges(a, b, c)
    scale = max(np.max(np.abs(ab)), np.max(np.abs(ac)), np.max(np.abs(bc)))
    if scale == 0.0:
        raise InputError("a, b, c form a degenerate triangle (all corners coincide)")
    ab, ac, bc = ab / scale, ac / scale, bc / scale
    cr = np.cross(ab, ac)
    twice_area = float(np.sqrt(cr @ cr))
    longest_sq = max(ab @ ab, ac @ ac, bc @ bc)
    if twice_area <= _DEGENERATE_TOLERANCE * longest_sq:
        raise InputError("a, b, c form a degenerate triangle (collinear corners, zero area)")
    return cr / twice_area


def _perpendicular(u: np.ndarray) -> np.ndarray:
    """Return a unit vector perpendicular to the unit vector `u`: ``normalize(u x e_k)``.

    ``e_k`` is the coordinate axis least aligned with `u` (smallest ``|u_k|``, the lowest
    index on ties), so the result is deterministic and well conditioned.
    """
    e = np.zeros(3)
    e[int(np.argmin(np.abs(u)))] = 1.0
    p = np.cross(u, e)
    return p / np.sqrt(p @ p)


def align_axis_angle(heading: ArrayLike, target: ArrayLike) -> tuple[np.ndarray, float]:
    """Axis and angle of the shortest rotation turning direction `heading` onto `target`.

    The "aim" helper: ``rotvec_to_matrix(axis * angle) @ unit(heading) == unit(target)``.
    In general ``axis = unit(heading x target)`` and
    ``angle = atan2(|heading x target|, heading . target)`` (for unit inputs).

    When the directions are parallel or anti-parallel (their unit cross product shorter than
    1e-12) the axis is not determined by the inputs; then the angle is exactly ``0.0``
    (parallel) or ``pi`` (anti-parallel) and the axis is ``unit(heading x e_k)``, ``e_k``
    the coordinate axis least aligned with `heading` (lowest index on ties). That axis is
    always perpendicular to `heading`, which the anti-parallel case requires.

    Args:
        heading: ``(3,)`` current direction; need not be unit length, must be non-zero.
        target: ``(3,)`` wanted direction; need not be unit length, must be non-zero.

    Returns:
        ``(axis, angle)``: ``axis`` a ``(3,)`` unit vector, ``angle`` in ``[0, pi]`` [rad].

    Raises:
        InputError: if an argument has the wrong shape, is not finite, or is zero.
    """
    h = _normalized(_as_float_array(heading, "heading", (3,), batch=False), "heading", "3-vector")
    t = _normalized(_as_float_array(target, "target", (3,), batch=False), "target", "3-vector")
    cr = np.cross(h, t)
    s = float(np.sqrt(cr @ cr))
    d = float(h @ t)
    if s <= _PARALLEL_TOLERANCE:
        return _perpendicular(h), (0.0 if d > 0.0 else float(np.pi))
    # Remove the rounding-level component along `heading`: near angle pi it would tilt the
    # axis and send `heading` off `target`.
    axis = cr - (cr @ h) * h
    axis /= np.sqrt(axis @ axis)
    return axis, float(np.arctan2(s, d))
