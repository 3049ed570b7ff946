"""Independent references for the signed distance of shapes, in NumPy, and coal's answer.

Support functions, point signed distances and surface samples of each shape written
straight from their definitions (none of the kernels' code), the support bound that
certifies a signed distance from below, random shapes, and the same pair built in coal.
"""

import coal
import numpy as np
from scipy.spatial.transform import Rotation

import iksolve as ik
from iksolve.kernels.layout import S_HALF

KIND_NAMES = ("sphere", "capsule", "box", "cylinder", "half_space")
TYPES = (ik.Sphere, ik.Capsule, ik.Box, ik.Cylinder, ik.HalfSpace)


def size(shape) -> float:
    """The kernels' length scale of a shape: its half extents and radius summed."""
    return float(shape.row[S_HALF:S_HALF + 4].sum())


def _capsule_segment(shape):
    """(centre, unit axis, half length) of a capsule."""
    pose = shape.pose
    return pose[:3, 3], pose[:3, 2], float(shape.row[S_HALF + 2])


def support_value(shape, u: np.ndarray) -> float:
    """max over the shape of u . x for the unit u (inf where unbounded: a half-space)."""
    if isinstance(shape, ik.HalfSpace):
        return shape.offset if np.allclose(u, shape.normal, atol=1e-9) else np.inf
    pose = shape.pose
    rotation, centre = pose[:3, :3], pose[:3, 3]
    local = rotation.T @ u
    if isinstance(shape, ik.Sphere):
        return float(u @ centre + shape.radius)
    if isinstance(shape, ik.Capsule):
        c, axis, half = _capsule_segment(shape)
        return float(u @ c + half * abs(u @ axis) + shape.radius)
    if isinstance(shape, ik.Box):
        return float(u @ centre + shape.half_extents @ np.abs(local))
    return float(u @ centre + shape.radius * np.hypot(local[0], local[1])
                 + 0.5 * shape.length * abs(local[2]))


def lower_bound(a, b, u: np.ndarray) -> float:
    """A lower bound of the signed distance of a and b from any unit u (a toward b).

    min over b of u . y - max over a of u . x: the gap between the slabs along u. The
    signed distance is the largest of these over u, apart or overlapping.
    """
    u = np.asarray(u, dtype=float) / np.linalg.norm(u)
    return -support_value(b, -u) - support_value(a, u)


def point_distance(shape, p: np.ndarray) -> float:
    """Signed distance of the point p to the shape's surface (< 0 inside)."""
    if isinstance(shape, ik.HalfSpace):
        return float(shape.normal @ p - shape.offset)
    pose = shape.pose
    local = pose[:3, :3].T @ (p - pose[:3, 3])
    if isinstance(shape, ik.Sphere):
        return float(np.linalg.norm(local) - shape.radius)
    if isinstance(shape, ik.Capsule):
        c, axis, half = _capsule_segment(shape)
        t = np.clip((p - c) @ axis, -half, half)
        return float(np.linalg.norm(p - c - t * axis) - shape.radius)
    if isinstance(shape, ik.Box):
        q = np.abs(local) - shape.half_extents
    else:
        q = np.array([np.hypot(local[0], local[1]) - shape.radius,
                      abs(local[2]) - 0.5 * shape.length])
    return float(np.linalg.norm(np.maximum(q, 0.0)) + min(q.max(), 0.0))


def surface_points(shape, rng: np.random.Generator, count: int) -> np.ndarray:
    """(count, 3) random points on the shape's surface (a half-space: its plane, near)."""
    if isinstance(shape, ik.HalfSpace):
        pts = shape.pose[:3, 3] + rng.normal(size=(count, 3)) * 3.0
        return pts - np.outer(pts @ shape.normal - shape.offset, shape.normal)
    pose = shape.pose
    out = []
    for _ in range(count):
        local = rng.normal(size=3)
        if isinstance(shape, ik.Sphere):
            local = shape.radius * local / np.linalg.norm(local)
        elif isinstance(shape, ik.Capsule):
            half = float(shape.row[S_HALF + 2])
            side = rng.random() < 0.5
            if side:
                local[2] = 0.0
            local = shape.radius * local / np.linalg.norm(local)
            local[2] += rng.uniform(-half, half) if side else np.sign(local[2]) * half
        elif isinstance(shape, ik.Box):
            h = shape.half_extents
            local = rng.uniform(-h, h)
            k = rng.integers(3)
            local[k] = h[k] * rng.choice((-1.0, 1.0))
        else:
            angle, rho = rng.uniform(0, 2 * np.pi), shape.radius
            half = 0.5 * shape.length
            if rng.random() < 0.5:
                local = np.array([rho * np.cos(angle), rho * np.sin(angle),
                                  rng.uniform(-half, half)])
            else:
                rho *= np.sqrt(rng.random())
                local = np.array([rho * np.cos(angle), rho * np.sin(angle),
                                  half * rng.choice((-1.0, 1.0))])
        out.append(pose[:3, :3] @ local + pose[:3, 3])
    return np.array(out)


def random_pose(rng: np.random.Generator, spread: float) -> np.ndarray:
    """(4, 4) a random rotation at a normal random point of deviation `spread`."""
    out = np.eye(4)
    out[:3, :3] = Rotation.random(random_state=rng).as_matrix()
    out[:3, 3] = rng.normal(size=3) * spread
    return out


def random_shape(rng: np.random.Generator, kind: int, spread: float = 0.8):
    """A random shape of `kind` (sizes 0.05 to 1) near the origin."""
    pose = random_pose(rng, spread)
    if kind == 0:
        return ik.Sphere(pose[:3, 3], rng.uniform(0.05, 1.0))
    if kind == 1:
        tip = pose[:3, 3] + pose[:3, 2] * rng.uniform(0.1, 1.5)
        return ik.Capsule(pose[:3, 3], tip, rng.uniform(0.05, 0.6))
    if kind == 2:
        return ik.Box(pose, rng.uniform(0.05, 1.0, size=3))
    if kind == 3:
        return ik.Cylinder(pose, rng.uniform(0.05, 1.0), rng.uniform(0.1, 2.0))
    return ik.HalfSpace(pose[:3, 2], rng.normal() * spread)


def to_coal(shape):
    """(coal geometry, coal.Transform3s) of a shape."""
    if isinstance(shape, ik.HalfSpace):
        return (coal.Halfspace(shape.normal, shape.offset),
                coal.Transform3s(np.eye(3), np.zeros(3)))
    pose = shape.pose
    placement = coal.Transform3s(pose[:3, :3], pose[:3, 3])
    if isinstance(shape, ik.Sphere):
        return coal.Sphere(shape.radius), placement
    if isinstance(shape, ik.Capsule):
        return coal.Capsule(shape.radius, 2.0 * float(shape.row[S_HALF + 2])), placement
    if isinstance(shape, ik.Box):
        return coal.Box(*(2.0 * shape.half_extents)), placement
    return coal.Cylinder(shape.radius, shape.length), placement


def coal_distance(a, b, tolerance: float = 1e-6):
    """coal's (distance, p_a, p_b, normal) with signed distance, GJK and EPA at `tolerance`."""
    geom_a, pose_a = to_coal(a)
    geom_b, pose_b = to_coal(b)
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    request.gjk_tolerance = tolerance
    request.epa_tolerance = tolerance
    result = coal.DistanceResult()
    d = coal.distance(geom_a, pose_a, geom_b, pose_b, request, result)
    return (d, np.array(result.getNearestPoint1()), np.array(result.getNearestPoint2()),
            np.array(result.normal))
