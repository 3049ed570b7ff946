"""Signed distance between two collision shapes, compiled: closed forms, GJK/EPA for the rest.

A shape (layout's SHAPE_FIELDS) is a convex core swollen by a radius, so every pair is its
cores' signed distance less both radii. `shape_distance` writes

    out (10,) = [distance, p_a (3), p_b (3), normal (3)]   (world coordinates)

p_a on a's surface, p_b on b's, the unit normal pointing from a toward b (moving b along it
increases the distance), distance = normal . (p_b - p_a): > 0 apart, < 0 the penetration
depth (the shortest translation that separates them), to first order
d' = normal . (velocity of p_b - velocity of p_a) under rigid motions of a and b.

Closed forms, exact: sphere-sphere, sphere-capsule and capsule-capsule (points and
segments), a sphere or capsule and a box (the segment's convex piecewise-quadratic distance
to the box; when it touches, the least overlap over the box's face normals and the
segment x edge directions), sphere-cylinder, and anything against a half-space (the core's
support point along -n). Box-box, box-cylinder, capsule-cylinder and cylinder-cylinder go
through `iksolve.kernels.gjk`. Closed forms are exact to rounding; GJK/EPA stop at a
duality gap of 1e-10 of the pair's scale (both sizes and the distance between origins).
Where the direction is not defined (coincident centres, a point on a segment, crossing
segments) a fixed perpendicular is taken; no finite input gives NaN. Two half-spaces have
no finite answer: `shape_distance` returns False and writes distance -inf, each row's
origin and -n_a.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .gjk import core_distance, core_support, write_answer
from .layout import BOX, CAPSULE, CYLINDER, HALF_SPACE, S_HALF, S_RADIUS, SHAPE_FLOATS, SPHERE
from .vec3 import (
    Vec,
    axis,
    clamp,
    cross,
    dir_to_local,
    dir_to_world,
    dot,
    madd,
    mul,
    norm,
    origin,
    perpendicular,
    sign,
    sub,
    to_local,
    to_world,
)

# Tolerances are relative to a pair's scale: both sizes and the distance between origins.
_TINY = 1e-14  # x scale: nearer than this, two cores touch and the normal is chosen
_PARALLEL = 1e-12  # |u x v| of unit directions below this: parallel


@njit(cache=True)
def _thin(out: np.ndarray, qa: Vec, qb: Vec, ra: float, rb: float, fallback: Vec,
          scale: float) -> None:
    """Out <- the pair of two thin cores (points or segments) nearest at qa and qb.

    `fallback` is the unit normal taken when qa and qb (nearly) coincide.
    """
    v = sub(qb, qa)
    size = norm(v)
    normal = mul(1.0 / size, v) if size > _TINY * scale else fallback
    write_answer(out, dot(normal, v) - ra - rb, madd(qa, ra, normal), madd(qb, -rb, normal), normal)


@njit(cache=True)
def _on_segment(c: Vec, u: Vec, h: float, p: Vec) -> float:
    """The parameter t in [-h, h] of the point c + t u (u unit) nearest `p`."""
    return clamp(dot(sub(p, c), u), -h, h)


@njit(cache=True)
def _segments(c1: Vec, u1: Vec, h1: float, c2: Vec, u2: Vec,
              h2: float) -> tuple[float, float]:
    """Parameters (s, t) of the nearest points c1 + s u1, c2 + t u2 of two segments.

    u1, u2 are unit; parallel segments take the middle of their overlap (Ericson 5.1.9).
    """
    r = sub(c1, c2)
    b, c, f = dot(u1, u2), dot(u1, r), dot(u2, r)
    denom = 1.0 - b * b
    if denom > _PARALLEL:
        s = clamp((b * f - c) / denom, -h1, h1)
    else:  # segment 2 covers [-c - h2, -c + h2] along u1
        s = clamp(0.5 * (max(-h1, -c - h2) + min(h1, -c + h2)), -h1, h1)
    t = clamp(b * s + f, -h2, h2)
    return clamp(b * t - c, -h1, h1), t


@njit(cache=True)
def _segment_of(row: np.ndarray) -> tuple[Vec, Vec, float]:
    """A capsule's segment: centre, unit direction, half length."""
    return origin(row), axis(row, 2), row[S_HALF + 2]


@njit(cache=True)
def _with(v: Vec, k: int, x: float) -> Vec:
    """`v` with component k set to x."""
    return (x if k == 0 else v[0], x if k == 1 else v[1], x if k == 2 else v[2])


@njit(cache=True)
def _point_box(p: Vec, half: Vec, scale: float) -> tuple[float, Vec, Vec]:
    """A point p (box coordinates) and a box: (signed distance, box point, normal to box).

    Inside (or on the surface), the way out is through the nearest face.
    """
    q = (clamp(p[0], -half[0], half[0]), clamp(p[1], -half[1], half[1]),
         clamp(p[2], -half[2], half[2]))
    v = sub(q, p)
    size = norm(v)
    if size > _TINY * scale:
        return size, q, mul(1.0 / size, v)
    k = 0
    for i in range(1, 3):
        if half[i] - abs(p[i]) < half[k] - abs(p[k]):
            k = i
    s = sign(p[k])
    return abs(p[k]) - half[k], _with(q, k, s * half[k]), _with((0.0, 0.0, 0.0), k, -s)


@njit(cache=True)
def _point_cylinder(p: Vec, radius: float, h: float, scale: float) -> tuple[float, Vec, Vec]:
    """A point p (cylinder coordinates) and a cylinder: like `_point_box`."""
    rho = np.sqrt(p[0] * p[0] + p[1] * p[1])
    ex, ey = (p[0] / rho, p[1] / rho) if rho > 0.0 else (1.0, 0.0)
    rq, zq = min(rho, radius), clamp(p[2], -h, h)
    q = (rq * ex, rq * ey, zq)
    v = sub(q, p)
    size = norm(v)
    if size > _TINY * scale:
        return size, q, mul(1.0 / size, v)
    if radius - rho < h - abs(p[2]):
        return rho - radius, (radius * ex, radius * ey, zq), (-ex, -ey, 0.0)
    s = sign(p[2])
    return abs(p[2]) - h, (q[0], q[1], s * h), (0.0, 0.0, -s)


@njit(cache=True)
def _box_gap(p: Vec, half: Vec) -> float:
    """Squared distance of the point p (box coordinates) to the box."""
    total = 0.0
    for i in range(3):
        excess = abs(p[i]) - half[i]
        if excess > 0.0:
            total += excess * excess
    return total


@njit(cache=True)
def _segment_box_apart(c: Vec, u: Vec, h: float, half: Vec) -> float:
    """The t in [-h, h] minimising the distance of c + t u to the box (box coordinates).

    The squared distance is convex and quadratic between the t where the segment crosses a
    face plane, so each piece's minimiser is exact; a flat piece gives its middle.
    """
    ts = np.empty(8)
    ts[0], ts[1], n = -h, h, 2
    for i in range(3):
        if u[i] != 0.0:
            for side in (-1.0, 1.0):
                t = (side * half[i] - c[i]) / u[i]
                if -h < t < h:
                    j = n
                    while j > 1 and ts[j - 1] > t:  # keep ts sorted; ts[0] = -h is least
                        ts[j] = ts[j - 1]
                        j -= 1
                    ts[j] = t
                    n += 1
    best_t, best = 0.0, np.inf
    for k in range(n - 1):
        lo, hi = ts[k], ts[k + 1]
        mid = 0.5 * (lo + hi)
        a = b = 0.0
        for i in range(3):
            x = c[i] + mid * u[i]
            if x > half[i]:
                a += u[i] * u[i]
                b += (c[i] - half[i]) * u[i]
            elif x < -half[i]:
                a += u[i] * u[i]
                b += (c[i] + half[i]) * u[i]
        t = clamp(-b / a, lo, hi) if a > 0.0 else mid
        gap = _box_gap(madd(c, t, u), half)
        if gap < best:
            best_t, best = t, gap
    return best_t


@njit(cache=True)
def _clipped_middle(c: Vec, u: Vec, h: float, half: Vec, k: int) -> float:
    """The middle of the t in [-h, h] where c + t u lies over face k's rectangle."""
    lo, hi = -h, h
    for i in range(3):
        if i != k and u[i] != 0.0:
            t0, t1 = (-half[i] - c[i]) / u[i], (half[i] - c[i]) / u[i]
            lo, hi = max(lo, min(t0, t1)), min(hi, max(t0, t1))
    return clamp(0.5 * (lo + hi), -h, h)


@njit(cache=True)
def _segment_box_overlap(c: Vec, u: Vec, h: float, half: Vec) -> tuple[float, Vec, Vec, Vec]:
    """A segment touching a box (box coordinates), through the axis of least overlap.

    Returns (signed distance, segment point, box point, normal from segment to box). The
    candidates are the faces of the Minkowski sum: the box's face normals and u x each
    edge direction; every unit axis bounds the signed distance from below.
    """
    best, best_axis, best_kind, best_sign = -np.inf, (1.0, 0.0, 0.0), 0, 1.0
    for candidate in range(6):  # 0-2: face normal k, 3-5: u x edge direction k
        line = _with((0.0, 0.0, 0.0), candidate % 3, 1.0)
        if candidate >= 3:
            line = cross(u, line)
            size = norm(line)
            if size < _PARALLEL:
                continue
            line = mul(1.0 / size, line)
        centre = dot(line, c)
        reach = h * abs(dot(line, u)) + (half[0] * abs(line[0]) + half[1] * abs(line[1])
                                        + half[2] * abs(line[2]))
        gap = abs(centre) - reach
        if gap > best:
            best, best_axis, best_kind, best_sign = gap, line, candidate, sign(centre)
    normal = mul(-best_sign, best_axis)
    k = best_kind % 3
    if best_kind < 3:  # the segment's deepest point, over the box face facing it
        along = dot(normal, u)
        t = h * sign(along) if abs(along) > _PARALLEL else _clipped_middle(c, u, h, half, k)
        p = madd(c, t, u)
        face = (clamp(p[0], -half[0], half[0]), clamp(p[1], -half[1], half[1]),
                clamp(p[2], -half[2], half[2]))
        return best, p, _with(face, k, best_sign * half[k]), normal
    corner = (-half[0] * sign(normal[0]), -half[1] * sign(normal[1]), -half[2] * sign(normal[2]))
    edge_c, edge_u = _with(corner, k, 0.0), _with((0.0, 0.0, 0.0), k, 1.0)  # the edge facing it
    s, t = _segments(c, u, h, edge_c, edge_u, half[k])
    return best, madd(c, s, u), madd(edge_c, t, edge_u), normal


@njit(cache=True)
def _segment_box(out: np.ndarray, row_a: np.ndarray, row_b: np.ndarray, scale: float) -> None:
    """Out <- a sphere or capsule (row_a, a segment of half length 0 or more) and a box."""
    c, u, h = _segment_of(row_a)
    c, u = to_local(row_b, c), dir_to_local(row_b, u)
    half = (row_b[S_HALF], row_b[S_HALF + 1], row_b[S_HALF + 2])
    if h == 0.0:
        d, q, normal = _point_box(c, half, scale)
        p = c
    else:
        t = _segment_box_apart(c, u, h, half)
        p = madd(c, t, u)
        if _box_gap(p, half) > (_TINY * scale) ** 2:
            d, q, normal = _point_box(p, half, scale)
        else:
            d, p, q, normal = _segment_box_overlap(c, u, h, half)
    normal = dir_to_world(row_b, normal)
    ra = row_a[S_RADIUS]
    write_answer(out, d - ra, madd(to_world(row_b, p), ra, normal), to_world(row_b, q), normal)


@njit(cache=True)
def _point_cylinder_pair(out: np.ndarray, row_a: np.ndarray, row_b: np.ndarray,
                         scale: float) -> None:
    """Out <- a sphere (or a capsule of length 0) and a cylinder."""
    p = to_local(row_b, origin(row_a))
    d, q, normal = _point_cylinder(p, row_b[S_HALF], row_b[S_HALF + 2], scale)
    normal = dir_to_world(row_b, normal)
    ra = row_a[S_RADIUS]
    write_answer(out, d - ra, madd(origin(row_a), ra, normal), to_world(row_b, q), normal)


@njit(cache=True)
def _half_space(out: np.ndarray, kind_a: int, row_a: np.ndarray, row_b: np.ndarray) -> None:
    """Out <- any shape but a half-space (a) and a half-space (b)."""
    n = axis(row_b, 2)
    inward = mul(-1.0, n)
    p = core_support(kind_a, row_a, inward, 0.0)
    d = dot(n, sub(p, origin(row_b)))
    ra = row_a[S_RADIUS]
    write_answer(out, d - ra, madd(p, ra, inward), madd(p, -d, n), inward)


@njit(cache=True)
def _size(row: np.ndarray) -> float:
    """A length of the shape's size: its half extents and radius summed."""
    return row[S_HALF] + row[S_HALF + 1] + row[S_HALF + 2] + row[S_RADIUS]


@njit(cache=True)
def _ordered(kind_a: int, row_a: np.ndarray, kind_b: int, row_b: np.ndarray,
             out: np.ndarray) -> bool:
    """`shape_distance` for kind_a <= kind_b."""
    scale = _size(row_a) + _size(row_b) + norm(sub(origin(row_b), origin(row_a)))
    ra, rb = row_a[S_RADIUS], row_b[S_RADIUS]
    if kind_b == HALF_SPACE:
        if kind_a == HALF_SPACE:
            write_answer(out, -np.inf, origin(row_a), origin(row_b), mul(-1.0, axis(row_a, 2)))
            return False
        _half_space(out, kind_a, row_a, row_b)
    elif kind_a == SPHERE and kind_b == SPHERE:
        _thin(out, origin(row_a), origin(row_b), ra, rb, (0.0, 0.0, 1.0), scale)
    elif kind_a == SPHERE and kind_b == CAPSULE:
        p = origin(row_a)
        c, u, h = _segment_of(row_b)
        _thin(out, p, madd(c, _on_segment(c, u, h, p), u), ra, rb, perpendicular(u), scale)
    elif kind_a == CAPSULE and kind_b == CAPSULE:
        c1, u1, h1 = _segment_of(row_a)
        c2, u2, h2 = _segment_of(row_b)
        s, t = _segments(c1, u1, h1, c2, u2, h2)
        across = cross(u1, u2)
        size = norm(across)
        fallback = mul(1.0 / size, across) if size > _PARALLEL else perpendicular(u1)
        _thin(out, madd(c1, s, u1), madd(c2, t, u2), ra, rb, fallback, scale)
    elif kind_b == BOX and kind_a <= CAPSULE:
        _segment_box(out, row_a, row_b, scale)
    elif kind_b == CYLINDER and (kind_a == SPHERE or (kind_a == CAPSULE
                                                     and row_a[S_HALF + 2] == 0.0)):
        _point_cylinder_pair(out, row_a, row_b, scale)
    else:  # box-box, box-cylinder, capsule-cylinder, cylinder-cylinder
        core_distance(kind_a, row_a, kind_b, row_b, scale, out)
        if ra > 0.0:
            out[0] -= ra
            for k in range(3):
                out[1 + k] += ra * out[7 + k]
    return True


@njit(cache=True)
def _first(row_a: np.ndarray, row_b: np.ndarray) -> bool:
    """True when row_a comes first in lexicographic order (or equals row_b)."""
    for i in range(SHAPE_FLOATS):
        if row_a[i] != row_b[i]:
            return row_a[i] < row_b[i]
    return True


@njit(cache=True)
def shape_distance(kind_a: int, row_a: np.ndarray, kind_b: int, row_b: np.ndarray,
                   out: np.ndarray) -> bool:
    """Signed distance of shapes (kind_a, row_a) and (kind_b, row_b), world rows (SHAPE_FLOATS,).

    out (10,) <- [distance, p_a (3), p_b (3), normal (3)] (see the module). The pair is
    computed in one order (kinds ascending, then rows), so swapping a and b swaps the answer
    exactly. Returns False for two half-spaces (distance -inf), True otherwise.
    """
    if kind_a < kind_b or (kind_a == kind_b and _first(row_a, row_b)):
        return _ordered(kind_a, row_a, kind_b, row_b, out)
    valid = _ordered(kind_b, row_b, kind_a, row_a, out)
    for k in range(3):
        out[1 + k], out[4 + k] = out[4 + k], out[1 + k]
        out[7 + k] = -out[7 + k]
    return valid

