"""GJK and EPA between two shape cores, compiled: signed distance through support points.

A core is a shape without its swelling radius (layout's SHAPE_FIELDS): a point (sphere), a
segment (capsule), a box or a cylinder. Both methods work on the Minkowski difference
D = B - A, whose points are b - a: GJK (Gilbert, Johnson & Keerthi 1988) walks a simplex of
support points of D toward the point of D nearest the origin, which is the distance when
the cores are apart; when D holds the origin, EPA (van den Bergen 2001) grows a polytope
inside D from GJK's last simplex until its face nearest the origin lies on D's surface,
which is the penetration depth and direction. EPA also takes over from a GJK that ends
near a touch without meeting its tolerance, where the direction of the tiny nearest
vector is lost to rounding. Tolerances are relative to `scale` (the cores' sizes and the
distance between their origins) and both stop after a fixed number of steps, whatever
happens.

A work row of W (n, 9) is one support point: w = b - a (0:3), a (3:6), b (6:9).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .layout import BOX, CAPSULE, CYLINDER, S_HALF
from .vec3 import (
    Vec,
    cross,
    dir_to_local,
    dot,
    madd,
    mul,
    norm,
    perpendicular,
    sub,
    to_world,
)

_GJK_STEPS = 128
_GJK_TOL = 1e-10  # x scale: GJK's duality gap at which it stops, and the overlap test
_NEAR = 1e-6  # x scale: nearer than this, an unconverged GJK hands over to EPA
_EPA_VERTICES = 128
_EPA_FACES = 2 * _EPA_VERTICES
_EPA_TOL = 1e-10  # x scale: EPA's gap between a face and the support beyond it
_COPLANAR = 1e-12  # 1 - cos of the angle between unit normals of faces in one plane
_FLAT = 1e-12  # x scale: a new EPA vertex nearer a line or plane than this adds nothing
_TETRAHEDRON = ((0, 1, 2, 3), (0, 2, 3, 1), (0, 3, 1, 2), (1, 3, 2, 0))  # faces, corner opposite


@njit(cache=True)
def _side(x: float, tie: float) -> float:
    """The sign of x, and `tie` for 0."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else tie)


@njit(cache=True)
def core_support(kind: int, row: np.ndarray, d: Vec, tie: float) -> Vec:
    """The point of the core of (kind, row) farthest along the world direction `d`.

    `tie` is the local coordinate taken (x its half extent) where `d` is square to an axis:
    1.0 picks a corner, as GJK wants, 0.0 the middle of the face or edge.
    """
    x, y, z = dir_to_local(row, d)
    px = py = pz = 0.0
    if kind == BOX:
        px = row[S_HALF] * _side(x, tie)
        py = row[S_HALF + 1] * _side(y, tie)
    elif kind == CYLINDER:
        rho = np.sqrt(x * x + y * y)
        if rho > 0.0:
            px, py = row[S_HALF] * x / rho, row[S_HALF] * y / rho
    if kind == BOX or kind == CAPSULE or kind == CYLINDER:
        pz = row[S_HALF + 2] * _side(z, tie)
    return to_world(row, (px, py, pz))


@njit(cache=True)
def _support(kind_a: int, row_a: np.ndarray, kind_b: int, row_b: np.ndarray, d: Vec,
             W: np.ndarray, i: int) -> None:
    """W[i] <- the support point of D = B - A along `d`: b farthest along d, a along -d."""
    a = core_support(kind_a, row_a, mul(-1.0, d), 1.0)
    b = core_support(kind_b, row_b, d, 1.0)
    for k in range(3):
        W[i, k] = b[k] - a[k]
        W[i, 3 + k] = a[k]
        W[i, 6 + k] = b[k]


@njit(cache=True)
def _w(W: np.ndarray, i: int) -> Vec:
    """The point w of work row i."""
    return (W[i, 0], W[i, 1], W[i, 2])


@njit(cache=True)
def _a(W: np.ndarray, i: int) -> Vec:
    """The point a of work row i."""
    return (W[i, 3], W[i, 4], W[i, 5])


@njit(cache=True)
def _b(W: np.ndarray, i: int) -> Vec:
    """The point b of work row i."""
    return (W[i, 6], W[i, 7], W[i, 8])


@njit(cache=True)
def write_answer(out: np.ndarray, d: float, pa: Vec, pb: Vec, normal: Vec) -> None:
    """Out (10,) <- [d, pa, pb, normal]."""
    out[0] = d
    for k in range(3):
        out[1 + k] = pa[k]
        out[4 + k] = pb[k]
        out[7 + k] = normal[k]


@njit(cache=True)
def _triangle(a: Vec, b: Vec, c: Vec) -> tuple[float, float, float]:
    """Barycentric weights of the point of triangle abc nearest the origin.

    The foot of the origin on the plane when inside the triangle, else the nearest of the
    edges' nearest points. The foot comes from the normal ab x ac and its weights from the
    sub-triangles' areas, which stay accurate for slivers far from the origin (the normal
    equations of the edge vectors lose twice the digits).
    """
    ab, ac, bc = sub(b, a), sub(c, a), sub(c, b)
    g11, g22 = dot(ab, ab), dot(ac, ac)
    r1, r2 = -dot(a, ab), -dot(a, ac)
    normal = cross(ab, ac)
    area2 = dot(normal, normal)
    if area2 > 0.0:
        p = mul(dot(normal, a) / area2, normal)
        la = dot(cross(sub(b, p), sub(c, p)), normal) / area2
        lb = dot(cross(sub(c, p), sub(a, p)), normal) / area2
        lc = 1.0 - la - lb
        if la >= 0.0 and lb >= 0.0 and lc >= 0.0:
            return la, lb, lc
    s = min(max(r1 / g11, 0.0), 1.0) if g11 > 0.0 else 0.0
    p = madd(a, s, ab)
    best, weights = dot(p, p), (1.0 - s, s, 0.0)
    t = min(max(r2 / g22, 0.0), 1.0) if g22 > 0.0 else 0.0
    p = madd(a, t, ac)
    if dot(p, p) < best:
        best, weights = dot(p, p), (1.0 - t, 0.0, t)
    g33 = dot(bc, bc)
    u = min(max(-dot(b, bc) / g33, 0.0), 1.0) if g33 > 0.0 else 0.0
    p = madd(b, u, bc)
    if dot(p, p) < best:
        weights = (0.0, 1.0 - u, u)
    return weights


@njit(cache=True)
def _keep(W: np.ndarray, lam: np.ndarray, n: int) -> int:
    """Drop the rows of W[:n] whose weight lam is zero, keeping order; the rows left."""
    kept = 0
    for i in range(n):
        if lam[i] > 0.0:
            W[kept] = W[i]
            lam[kept] = lam[i]
            kept += 1
    return kept


@njit(cache=True)
def _nearest(W: np.ndarray, lam: np.ndarray, n: int) -> int:
    """Reduce the simplex W[:n] to the face nearest the origin, weights in lam.

    Returns the rows kept, or 4 (weights unset) when the tetrahedron holds the origin.
    """
    if n == 1:
        lam[0] = 1.0
        return 1
    if n == 2:
        a, b = _w(W, 0), _w(W, 1)
        ab = sub(b, a)
        size = dot(ab, ab)
        t = min(max(-dot(a, ab) / size, 0.0), 1.0) if size > 0.0 else 0.0
        lam[0], lam[1] = 1.0 - t, t
        return _keep(W, lam, 2)
    if n == 3:
        lam[0], lam[1], lam[2] = _triangle(_w(W, 0), _w(W, 1), _w(W, 2))
        return _keep(W, lam, 3)
    best, face, weights = np.inf, (0, 1, 2), (1.0, 0.0, 0.0)
    for f in range(1, 4):  # the faces through the newest corner, 3: the origin is beyond
        i, j, k, m = _TETRAHEDRON[f]  # face 0 (the last triangle, foot inside) toward it
        a, b, c = _w(W, i), _w(W, j), _w(W, k)
        normal = cross(sub(b, a), sub(c, a))
        if -dot(normal, a) * dot(normal, sub(_w(W, m), a)) > 0.0:
            continue  # the origin is on the inner side of this face (or the corner's)
        la, lb, lc = _triangle(a, b, c)
        p = madd(madd(mul(la, a), lb, b), lc, c)
        if dot(p, p) < best:
            best, face, weights = dot(p, p), (i, j, k), (la, lb, lc)
    if best == np.inf:
        return 4
    lam[:4] = 0.0
    lam[face[0]], lam[face[1]], lam[face[2]] = weights
    return _keep(W, lam, 4)


@njit(cache=True)
def _blend(W: np.ndarray, lam: np.ndarray, n: int, start: int) -> Vec:
    """Sum of lam[i] times columns start:start+3 of W[i] over the first n rows."""
    x = y = z = 0.0
    for i in range(n):
        x += lam[i] * W[i, start]
        y += lam[i] * W[i, start + 1]
        z += lam[i] * W[i, start + 2]
    return (x, y, z)


@njit(cache=True)
def _gjk(kind_a: int, row_a: np.ndarray, kind_b: int, row_b: np.ndarray, scale: float,
         W: np.ndarray, lam: np.ndarray) -> tuple[int, bool, Vec, Vec, Vec]:
    """GJK from the direction between the cores' origins: (rows of W, overlap, v, a, b).

    Apart, v = b - a is the nearest vector found whose duality gap (|v| less the lower
    bound from the support along -v) was least: the gap bounds the error of |v| and of
    its direction. Overlap: D holds the origin, comes within the tolerance of it, or came
    near it (_NEAR) without a small gap, where the direction of the tiny v is lost to
    rounding; W then holds EPA's first simplex.
    """
    tol = _GJK_TOL * scale
    d = sub(to_world(row_b, (0.0, 0.0, 0.0)), to_world(row_a, (0.0, 0.0, 0.0)))
    if dot(d, d) == 0.0:
        d = (1.0, 0.0, 0.0)
    _support(kind_a, row_a, kind_b, row_b, mul(-1.0, d), W, 0)
    n, lam[0] = 1, 1.0
    v, pa, pb = _w(W, 0), _blend(W, lam, 1, 3), _blend(W, lam, 1, 6)
    best, best_v, best_a, best_b = np.inf, v, pa, pb
    least = dot(v, v)
    for _ in range(_GJK_STEPS):
        vv = dot(v, v)
        least = min(least, vv)
        if vv <= tol * tol:
            return n, True, v, pa, pb
        _support(kind_a, row_a, kind_b, row_b, mul(-1.0, v), W, n)
        w = _w(W, n)
        gap = (vv - dot(v, w)) / np.sqrt(vv)
        if gap < best:
            best, best_v, best_a, best_b = gap, v, pa, pb
        if gap <= tol:
            break
        repeated = False
        for i in range(n):
            e = sub(w, _w(W, i))
            repeated = repeated or dot(e, e) <= tol * tol
        if repeated:
            break  # a support point again: no progress is left
        n = _nearest(W, lam, n + 1)
        if n == 4:
            return 4, True, v, pa, pb
        v_next = _blend(W, lam, n, 0)
        if dot(v_next, v_next) >= vv:
            break  # rounding stopped the descent
        v, pa, pb = v_next, _blend(W, lam, n, 3), _blend(W, lam, n, 6)
    near = best > tol and min(least, dot(v, v)) < (_NEAR * scale) ** 2
    return n, near, best_v, best_a, best_b


@njit(cache=True)
def _face(V: np.ndarray, F: np.ndarray, FN: np.ndarray, f: int, i: int, j: int,
          k: int) -> None:
    """Face f of the EPA polytope <- corners (i, j, k), anticlockwise seen from outside.

    FN[f] is its unit outward normal and its plane's distance from the origin; a face too
    thin to have a normal gets an infinite distance, so it is never the nearest.
    """
    F[f, 0], F[f, 1], F[f, 2] = i, j, k
    a = _w(V, i)
    normal = cross(sub(_w(V, j), a), sub(_w(V, k), a))
    size = norm(normal)
    if size > 0.0:
        normal = mul(1.0 / size, normal)
        FN[f, 3] = dot(normal, a)
    else:
        FN[f, 3] = np.inf
    FN[f, 0], FN[f, 1], FN[f, 2] = normal


@njit(cache=True)
def _tetrahedron(kind_a: int, row_a: np.ndarray, kind_b: int, row_b: np.ndarray, scale: float,
                 V: np.ndarray, n: int) -> bool:
    """Grow GJK's last simplex V[:n] into a tetrahedron of support points of D.

    Returns False when D is flat (no fourth point off the others' plane is found).
    """
    flat = _FLAT * scale
    while n < 4:
        found = False
        if n == 1:
            base = (0.0, 0.0, 1.0)
            dirs = ((1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, -1.0, 0.0),
                    (0.0, 0.0, 1.0), (0.0, 0.0, -1.0))
        elif n == 2:
            base = sub(_w(V, 1), _w(V, 0))
            p = perpendicular(base)
            q = cross(mul(1.0 / norm(base), base), p)
            dirs = (p, mul(-1.0, p), q, mul(-1.0, q), madd(p, 1.0, q), madd(p, -1.0, q))
        else:
            base = cross(sub(_w(V, 1), _w(V, 0)), sub(_w(V, 2), _w(V, 0)))
            base = mul(1.0 / norm(base), base)
            dirs = (base, mul(-1.0, base), base, base, base, base)  # two are tried
        for t in range(6 if n < 3 else 2):
            d = dirs[t]
            _support(kind_a, row_a, kind_b, row_b, d, V, n)
            e = sub(_w(V, n), _w(V, 0))
            if n == 1:
                off = norm(e)
            elif n == 2:
                off = norm(cross(e, mul(1.0 / norm(base), base)))
            else:
                off = abs(dot(e, base))
            if off > flat:
                found = True
                break
        if not found:
            return False
        n += 1
    return True


@njit(cache=True)
def _holding_foot(V: np.ndarray, F: np.ndarray, FN: np.ndarray, alive: np.ndarray, nf: int,
                  best: int, tol: float) -> int:
    """The face, of those in the nearest face's plane (to `tol`), deepest around its foot.

    Deepest: the least barycentric weight of its foot of the origin is the largest.
    Coplanar triangles split one face of D (two edges' parallelogram, say): the nearest
    by offset need not be the one holding the foot, whose weights give the witnesses.
    """
    chosen, inside = best, -np.inf
    for f in range(nf):
        turn = 1.0 - (FN[f, 0] * FN[best, 0] + FN[f, 1] * FN[best, 1] + FN[f, 2] * FN[best, 2])
        if not alive[f] or abs(FN[f, 3] - FN[best, 3]) > tol or turn > _COPLANAR:
            continue
        foot = mul(FN[f, 3], (FN[f, 0], FN[f, 1], FN[f, 2]))
        a, b, c = (sub(_w(V, F[f, 0]), foot), sub(_w(V, F[f, 1]), foot),
                   sub(_w(V, F[f, 2]), foot))
        normal = cross(sub(b, a), sub(c, a))
        area2 = dot(normal, normal)
        if area2 > 0.0:
            least = min(dot(cross(b, c), normal), dot(cross(c, a), normal),
                        dot(cross(a, b), normal)) / area2
            if least > inside:
                chosen, inside = f, least
    return chosen


@njit(cache=True)
def _epa(kind_a: int, row_a: np.ndarray, kind_b: int, row_b: np.ndarray, scale: float,
         W: np.ndarray, n: int, out: np.ndarray) -> bool:
    """EPA from GJK's last simplex W[:n]; out (10,) <- [distance, a, b, normal] of cores.

    The origin may also lie just outside D (a near touch): the nearest face's offset is
    then negative and the distance comes out positive. The witnesses are the nearest
    face's points at the foot of the origin; if the polytope fills up first (the least
    translation is a curve of directions, as for coaxial cylinders), the support points
    along the best normal so far, whose gap is a (deeper) lower bound. Returns False when
    D is flat, leaving out untouched.
    """
    V = np.empty((_EPA_VERTICES, 9))
    V[:n] = W[:n]
    if not _tetrahedron(kind_a, row_a, kind_b, row_b, scale, V, n):
        return False
    F = np.empty((_EPA_FACES, 3), dtype=np.int64)
    FN = np.empty((_EPA_FACES, 4))
    alive = np.zeros(_EPA_FACES, dtype=np.bool_)
    edges = np.empty((3 * _EPA_FACES, 2), dtype=np.int64)
    for f in range(4):
        i, j, k, m = _TETRAHEDRON[f]
        a = _w(V, i)
        if dot(cross(sub(_w(V, j), a), sub(_w(V, k), a)), sub(_w(V, m), a)) > 0.0:
            j, k = k, j
        _face(V, F, FN, f, i, j, k)
        alive[f] = True
    nv, nf = 4, 4
    tol, flat = _EPA_TOL * scale, _FLAT * scale
    converged = full = False
    normal = (0.0, 0.0, 1.0)
    while nv < _EPA_VERTICES and not full:
        best, nearest = -1, np.inf
        for f in range(nf):
            if alive[f] and FN[f, 3] < nearest:
                best, nearest = f, FN[f, 3]
        if best < 0:
            return False
        normal = (FN[best, 0], FN[best, 1], FN[best, 2])
        _support(kind_a, row_a, kind_b, row_b, normal, V, nv)
        w = _w(V, nv)
        if dot(normal, w) - nearest <= tol:
            converged = True
            break
        ne = 0
        for f in range(nf):
            if not alive[f] or dot((FN[f, 0], FN[f, 1], FN[f, 2]),
                                   sub(w, _w(V, F[f, 0]))) <= flat:
                continue
            alive[f] = False
            for e in range(3):
                p, q = F[f, e], F[f, (e + 1) % 3]
                twin = -1
                for g in range(ne):
                    if edges[g, 0] == q and edges[g, 1] == p:
                        twin = g
                        break
                if twin >= 0:  # shared by two visible faces: not on the horizon
                    ne -= 1
                    edges[twin] = edges[ne]
                else:
                    edges[ne, 0], edges[ne, 1] = p, q
                    ne += 1
        slot = 0
        for g in range(ne):
            while slot < nf and alive[slot]:
                slot += 1
            if slot == _EPA_FACES:
                full = True  # no room left: the polytope is no longer closed
                break
            _face(V, F, FN, slot, edges[g, 0], edges[g, 1], nv)
            alive[slot] = True
            nf = max(nf, slot + 1)
        nv += 1
    if not converged:  # at capacity: the support points along the best normal found
        m = mul(-1.0, normal)
        pa = core_support(kind_a, row_a, m, 0.0)
        pb = core_support(kind_b, row_b, normal, 0.0)
        write_answer(out, dot(m, sub(pb, pa)), pa, pb, m)
        return True
    holder = _holding_foot(V, F, FN, alive, nf, best, tol)
    i, j, k = F[holder, 0], F[holder, 1], F[holder, 2]
    foot = mul(nearest, normal)
    la, lb, lc = _triangle(sub(_w(V, i), foot), sub(_w(V, j), foot), sub(_w(V, k), foot))
    pa = madd(madd(mul(la, _a(V, i)), lb, _a(V, j)), lc, _a(V, k))
    pb = madd(madd(mul(la, _b(V, i)), lb, _b(V, j)), lc, _b(V, k))
    write_answer(out, -nearest, pa, pb, mul(-1.0, normal))
    return True


@njit(cache=True)
def core_distance(kind_a: int, row_a: np.ndarray, kind_b: int, row_b: np.ndarray,
                  scale: float, out: np.ndarray) -> None:
    """Signed distance of two cores (box, cylinder, segment or point; not both thin).

    out (10,) <- [distance, a's witness (3), b's witness (3), unit normal from a to b];
    distance < 0 is the penetration depth (EPA), the normal then the way to move b out.
    EPA also takes over when GJK ends near a touch without meeting its tolerance: EPA's
    face normals come from the (large) faces of D, and its plane offsets hold the sign.
    """
    W = np.empty((4, 9))
    lam = np.empty(4)
    n, overlap, v, pa, pb = _gjk(kind_a, row_a, kind_b, row_b, scale, W, lam)
    if overlap and _epa(kind_a, row_a, kind_b, row_b, scale, W, n, out):
        return
    size = norm(v)  # apart, or a touch where D is flat
    write_answer(out, size, pa, pb, mul(1.0 / size, v) if size > 0.0 else (0.0, 0.0, 1.0))
