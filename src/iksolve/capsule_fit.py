"""Capsules that enclose a point cloud (a mesh's vertices), fitted for small volume.

`fit_capsules` bounds the convex hull of the points, so it encloses every point and the
solid between them. The hull is cut across one of its two main principal axes into 1 to
`MAX_CAPSULES` slabs (`_cuttings` lists the cuts tried), and each slab (the hull's
vertices in it and the points where the hull's edges cross its two planes: the slab of
the hull exactly) gets the capsule of least volume found by a Nelder-Mead search over the
capsule's axis line and radius, its end points then set as short as the points allow.
The volumes of the capsules' unions are measured on shared random points; fewer capsules
win unless more save more than `EXTRA_CAPSULE_GAIN` of the volume. The result is
repeatable: the points are drawn from a fixed seed. SciPy's optimize and spatial modules
(0.4 s to import) are loaded by the first fit, not with iksolve.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from scipy.spatial import ConvexHull

MAX_CAPSULES = 4
"""Most capsules fitted to one point cloud."""
EXTRA_CAPSULE_GAIN = 0.15
"""One more capsule is taken only when it shrinks the total volume by more than this share."""
FIT_VERSION = 1
"""Changes when the fit changes, so that stored fits made by another version are not read."""
_MARGIN = 1e-9  # radius margin, as a share of the cloud's size: rounding never leaves a point out
_UNION_SAMPLES = 20_000  # points that measure a set of capsules' union
# the search's first simplex (6, 5): turns of 0.1 rad, shifts and radius slack of 0.05 (unit size)
_STEPS = np.vstack([np.zeros(5), np.diag([0.1, 0.1, 0.05, 0.05, 0.05])])


class FittedCapsule(NamedTuple):
    """A capsule: the segment `p0`-`p1` (3,) each, and `radius` [the points' units]."""

    p0: np.ndarray
    p1: np.ndarray
    radius: float


def segment_distances(points: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """(n,) exact distances of `points` (n, 3) from the segment `p0`-`p1`."""
    axis = p1 - p0
    length2 = float(axis @ axis)
    t = np.zeros(len(points)) if length2 == 0.0 else np.clip((points - p0) @ axis / length2,
                                                                 0.0, 1.0)
    return np.linalg.norm(points - (p0 + t[:, None] * axis), axis=1)


def fit_capsules(points: np.ndarray, max_capsules: int = MAX_CAPSULES) -> list[FittedCapsule]:
    """Capsules whose union holds the convex hull of `points` (n, 3), n >= 1, finite.

    Returns:
        1 to `max_capsules` capsules, in the points' coordinates.
    """
    from scipy.spatial import ConvexHull, QhullError

    cloud = np.asarray(points, dtype=float).reshape(-1, 3)
    center = cloud.mean(axis=0)
    size = float(np.abs(cloud - center).max())
    if size == 0.0:
        return [FittedCapsule(center.copy(), center.copy(), _MARGIN)]
    unit = (cloud - center) / size  # fit at unit size: the search's tolerances are absolute
    try:
        hull = ConvexHull(unit)
    except QhullError:  # flat or degenerate points: one capsule about them all
        return [_scaled(_fit_one(unit), center, size)]
    vertices, edges = unit[hull.vertices], _edges(hull)
    candidates = [[_fit_one(part) for part in _slabs(unit, vertices, edges, axis, cuts)]
                  for axis, cuts in _cuttings(_principal_axes(vertices), max_capsules)]
    samples = _samples(candidates)
    best: dict[int, tuple[float, list[FittedCapsule]]] = {}
    for fits in candidates:
        volume = _union_share(fits, samples)
        if len(fits) not in best or volume < best[len(fits)][0]:
            best[len(fits)] = (volume, fits)
    chosen = best[1]
    for count in sorted(best)[1:]:
        if best[count][0] < (1.0 - EXTRA_CAPSULE_GAIN) * chosen[0]:
            chosen = best[count]
    return [_scaled(fit, center, size) for fit in chosen[1]]


def _scaled(fit: FittedCapsule, center: np.ndarray, size: float) -> FittedCapsule:
    """`fit` taken back from unit size to the points' coordinates."""
    return FittedCapsule(center + size * fit.p0, center + size * fit.p1, size * fit.radius)


def _cuttings(axes: np.ndarray, most: int) -> list[tuple[np.ndarray, tuple[float, ...]]]:
    """The cuts tried: (axis, cut positions as shares of the extent along it).

    No cut; along the first two principal axes, one cut at a third, a half or two thirds,
    then 2 to ``most - 1`` cuts evenly spaced.
    """
    out: list[tuple[np.ndarray, tuple[float, ...]]] = [(axes[0], ())]
    for axis in axes[:2]:
        if most > 1:
            out += [(axis, (share,)) for share in (1.0 / 3.0, 0.5, 2.0 / 3.0)]
        out += [(axis, tuple(np.arange(1, count) / count)) for count in range(3, most + 1)]
    return out


def _samples(candidates: list[list[FittedCapsule]]) -> np.ndarray:
    """(UNION_SAMPLES, 3) random points (a fixed seed) in a box holding every capsule."""
    fits = [fit for fits in candidates for fit in fits]
    low = np.min([np.minimum(fit.p0, fit.p1) - fit.radius for fit in fits], axis=0)
    high = np.max([np.maximum(fit.p0, fit.p1) + fit.radius for fit in fits], axis=0)
    return np.random.default_rng(FIT_VERSION).uniform(low, high, size=(_UNION_SAMPLES, 3))


def _union_share(fits: list[FittedCapsule], samples: np.ndarray) -> float:
    """The share of `samples` inside any of the capsules: their union's volume, up to a factor."""
    inside = np.zeros(len(samples), dtype=bool)
    for fit in fits:
        inside |= segment_distances(samples, fit.p0, fit.p1) <= fit.radius
    return float(inside.mean())


def _edges(hull: ConvexHull) -> np.ndarray:
    """(e, 2) the hull's edges as pairs of point indices, each once."""
    triangles = hull.simplices
    pairs = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    return np.unique(np.sort(pairs, axis=1), axis=0)


def _principal_axes(points: np.ndarray) -> np.ndarray:
    """(3, 3) unit axes of the points' spread, largest first (rows)."""
    centered = points - points.mean(axis=0)
    _, _, rows = np.linalg.svd(centered, full_matrices=False)
    return rows


def _slabs(points: np.ndarray, vertices: np.ndarray, edges: np.ndarray, axis: np.ndarray,
           shares: tuple[float, ...]) -> list[np.ndarray]:
    """The points of the slabs of the hull between cuts across `axis`, each (m, 3).

    The cuts are at `shares` of the hull's extent along `axis`. A slab's points are the
    hull vertices within it and the points where hull edges cross its planes; their hull
    is the slab of the hull. Empty slabs are left out.
    """
    along = points @ axis
    low, high = float(along.min()), float(along.max())
    cuts = np.array([low, *(low + share * (high - low) for share in shares), high])
    count = len(cuts) - 1
    a, b = points[edges[:, 0]], points[edges[:, 1]]
    sa, sb = along[edges[:, 0]], along[edges[:, 1]]
    crossings = []
    for cut in cuts[1:-1]:
        crossing = (sa - cut) * (sb - cut) < 0.0
        share = (cut - sa[crossing]) / (sb[crossing] - sa[crossing])
        crossings.append(a[crossing] + share[:, None] * (b[crossing] - a[crossing]))
    vertex_along = vertices @ axis
    parts = []
    for k in range(count):
        inside = vertices[(vertex_along >= cuts[k]) & (vertex_along <= cuts[k + 1])]
        planes = [crossings[k - 1]] if k > 0 else []
        planes += [crossings[k]] if k < count - 1 else []
        part = np.concatenate([inside, *planes])
        if len(part):
            parts.append(part)
    return parts


def _tightest(params: np.ndarray, points: np.ndarray,
             frame: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float, float]:
    """The shortest capsule about the axis line and radius slack `params`, holding `points`.

    Args:
        params: (5,) two turns of the axis away from ``frame[0]`` (towards ``frame[1]`` and
            ``frame[2]``), two shifts of the line along ``frame[1]`` and ``frame[2]`` from
            the origin, and the radius' slack above the farthest point from the line.
        points: (m, 3) the points to hold, about the origin.
        frame: (3, 3) orthonormal rows.

    Returns:
        The line's origin and unit direction (3,) each, the radius, and the segment's ends
        ``t0``, ``t1`` along the line (``t1 < t0``: any point between them is the centre of
        a ball that holds the points).
    """
    direction = frame[0] + params[0] * frame[1] + params[1] * frame[2]
    direction = direction / np.linalg.norm(direction)
    origin = params[2] * frame[1] + params[3] * frame[2]
    offset = points - origin
    t = offset @ direction
    off_axis2 = np.maximum(np.einsum("ij,ij->i", offset, offset) - t * t, 0.0)
    radius = math.sqrt(float(off_axis2.max())) + abs(float(params[4]))
    reach = np.sqrt(np.maximum(radius * radius - off_axis2, 0.0))
    return origin, direction, radius, float((t + reach).min()), float((t - reach).max())


def _volume(params: np.ndarray, points: np.ndarray, frame: np.ndarray) -> float:
    """The volume of `_tightest`'s capsule: what the search minimises."""
    _, _, radius, t0, t1 = _tightest(params, points, frame)
    return math.pi * radius**2 * (max(t1 - t0, 0.0) + 4.0 / 3.0 * radius)


def _fit_one(points: np.ndarray) -> FittedCapsule:
    """The capsule of least volume found about `points` (m, 3), which it encloses."""
    from scipy.optimize import minimize

    mean = points.mean(axis=0)
    centered = points - mean
    frame = _principal_axes(centered)
    params = minimize(_volume, np.zeros(5), args=(centered, frame), method="Nelder-Mead",
                      options={"xatol": 1e-4, "fatol": 1e-6, "maxiter": 1000,
                               "initial_simplex": _STEPS}).x
    origin, direction, radius, t0, t1 = _tightest(params, centered, frame)
    if t1 < t0:  # a ball: any centre between t1 and t0 holds every point
        t0 = t1 = 0.5 * (t0 + t1)
    p0, p1 = mean + origin + t0 * direction, mean + origin + t1 * direction
    radius = max(radius, float(segment_distances(points, p0, p1).max()))
    return FittedCapsule(p0, p1, radius * (1.0 + _MARGIN) + _MARGIN)
