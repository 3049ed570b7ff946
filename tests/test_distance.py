"""Signed distance between shapes: against coal, certified by support bounds, properties.

Every answer is checked three ways: against coal (an independent C++ implementation:
closed forms and GJK/EPA of its own), against the support bound (for any unit u, the gap
between the slabs of a and b along u is a lower bound of the signed distance, and the
signed distance is the largest such gap, apart or overlapping), and for its witnesses
(on the surfaces, ``distance == normal . (p_b - p_a)``).
"""

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

import iksolve as ik
from distance_reference import (
    KIND_NAMES,
    coal_distance,
    lower_bound,
    point_distance,
    random_pose,
    random_shape,
    size,
    surface_points,
)
from iksolve.collision import signed_distance
from iksolve.kernels.distance import shape_distance
from iksolve.kernels.layout import BOX, CAPSULE, CYLINDER, HALF_SPACE, SPHERE

PAIRS = [(ka, kb) for ka, kb in itertools.combinations_with_replacement(range(5), 2)
         if (ka, kb) != (HALF_SPACE, HALF_SPACE)]
ITERATIVE = {(BOX, BOX), (BOX, CYLINDER), (CAPSULE, CYLINDER), (CYLINDER, CYLINDER)}
# Relative accuracy (x the pair's size and distance): closed forms are exact to rounding;
# GJK and EPA stop at a duality gap of 1e-10 (measured: at most 4e-10).
EXACT, ITERATED = 1e-12, 1e-8


def _ids(pairs):
    return [f"{KIND_NAMES[a]}-{KIND_NAMES[b]}" for a, b in pairs]


def _tolerance(a, b) -> float:
    """The accuracy asked of a pair: relative to its size and how far apart its origins are."""
    pair = tuple(sorted((a.kind, b.kind)))
    reach = size(a) + size(b) + np.linalg.norm(a.pose[:3, 3] - b.pose[:3, 3])
    return (ITERATED if pair in ITERATIVE else EXACT) * reach


def _at(x, y, z):
    """(4, 4) the translation to (x, y, z)."""
    out = np.eye(4)
    out[:3, 3] = x, y, z
    return out


def _moved(shape, offset):
    """`shape` translated by `offset` (3,)."""
    transform = np.eye(4)
    transform[:3, 3] = offset
    return shape.placed(transform)


def _pairs(ka, kb, seed, count):
    """Random pairs of kinds ka, kb, each also moved to touch and to overlap by 1e-3."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        a, b = random_shape(rng, ka), random_shape(rng, kb)
        yield a, b
        d, _, _, normal = signed_distance(a, b)
        if b.kind == HALF_SPACE or a.kind == HALF_SPACE or rng.random() < 0.5:
            yield a, _moved(b, -d * normal)
            yield a, _moved(b, -(d + 1e-3) * normal)


def _check_answer(a, b, answer, tol):
    """The witnesses and the normal are consistent and certify the distance from below."""
    d, pa, pb, normal = answer
    assert np.isfinite([d, *pa, *pb, *normal]).all()
    assert np.linalg.norm(normal) == pytest.approx(1.0, abs=1e-12)
    assert d == pytest.approx(normal @ (pb - pa), abs=tol)
    assert abs(point_distance(a, pa)) <= tol and abs(point_distance(b, pb)) <= tol
    assert lower_bound(a, b, normal) >= d - tol  # the signed distance is at least d
    if d > tol:  # apart: the witnesses are d apart, so the distance is at most d
        assert np.linalg.norm(pb - pa) == pytest.approx(d, abs=tol)


@pytest.mark.parametrize(("ka", "kb"), PAIRS, ids=_ids(PAIRS))
def test_matches_coal_and_is_certified(ka, kb):
    """Distance within 1e-8 of the size of coal's apart (coal at a 1e-10 tolerance), within
    1e-5 overlapping (coal's EPA at its default 1e-6); where coal reports a deeper overlap,
    its own normal certifies no more than ours (coal is not at the least translation)."""
    deeper_in_coal = 0
    for a, b in _pairs(ka, kb, seed=19 + 5 * ka + kb, count=40):
        tol = _tolerance(a, b)
        answer = signed_distance(a, b)
        _check_answer(a, b, answer, tol)
        d, _, _, normal = answer
        scale = size(a) + size(b)
        if d > 1e-6 * scale:
            coal_d, _, _, coal_normal = coal_distance(a, b, tolerance=1e-10)
            assert d == pytest.approx(coal_d, abs=1e-8 * scale)
            assert normal @ coal_normal >= 1.0 - 1e-6
        else:
            coal_d, _, _, coal_normal = coal_distance(a, b)
            if abs(d - coal_d) > 1e-5 * scale:
                assert coal_d < d and lower_bound(a, b, coal_normal) <= d + tol
                deeper_in_coal += 1
    # coal's sphere-cylinder test ignores the caps when the centre is inside (seen: ~10%)
    assert deeper_in_coal == 0 or (ka, kb) == (SPHERE, CYLINDER)


OVERLAP_PAIRS = [pair for pair in PAIRS if HALF_SPACE not in pair]


@pytest.mark.parametrize(("ka", "kb"), OVERLAP_PAIRS, ids=_ids(OVERLAP_PAIRS))
def test_overlap_is_the_least_translation(ka, kb):
    """No direction separates an overlapping pair with less than our depth: the best of
    300 random directions and coal's normal, then refined by Nelder-Mead, is no better."""
    rng = np.random.default_rng(7 + ka + 5 * kb)
    checked = 0
    while checked < 8:
        a, b = random_shape(rng, ka, 0.4), random_shape(rng, kb, 0.4)
        d, _, _, normal = signed_distance(a, b)
        if d >= 0.0:
            continue
        checked += 1
        starts = [*rng.normal(size=(300, 3)), coal_distance(a, b)[3], normal]
        best = max(starts, key=lambda u, a=a, b=b: lower_bound(a, b, u))
        refined = minimize(lambda u, a=a, b=b: -lower_bound(a, b, u), best, method="Nelder-Mead",
                           options={"xatol": 1e-10, "fatol": 1e-12})
        assert -refined.fun <= d + _tolerance(a, b)


CASES = {  # (a, b, signed distance, normal or None where any is right)
    "coincident spheres": (ik.Sphere((0, 0, 0), 1.0), ik.Sphere((0, 0, 0), 0.5), -1.5, None),
    "sphere centre on a capsule's axis": (ik.Sphere((0, 0, 0.2), 0.1),
                                          ik.Capsule((0, 0, -1), (0, 0, 1), 0.3), -0.4, None),
    "zero-length capsule": (ik.Capsule((0, 0, 0), (0, 0, 0), 0.3), ik.Sphere((0, 0, 1), 0.2),
                            0.5, (0, 0, 1)),
    "parallel capsules": (ik.Capsule((0, 0, 0), (1, 0, 0), 0.1),
                          ik.Capsule((0.5, 0.3, 0), (1.5, 0.3, 0), 0.1), 0.1, (0, 1, 0)),
    "collinear capsules": (ik.Capsule((0, 0, 0), (1, 0, 0), 0.1),
                           ik.Capsule((0.5, 0, 0), (1.5, 0, 0), 0.1), -0.2, None),
    "crossing capsules": (ik.Capsule((-1, 0, 0), (1, 0, 0), 0.1),
                          ik.Capsule((0, -1, 0), (0, 1, 0), 0.1), -0.2, (0, 0, 1)),
    "point on a box face": (ik.Sphere((1, 0.2, 0), 0.1), ik.Box(np.eye(4), (1, 1, 1)), -0.1,
                            (-1, 0, 0)),
    "point on a box edge": (ik.Sphere((1, 1, 0), 0.1), ik.Box(np.eye(4), (1, 1, 1)), -0.1,
                            None),
    "point on a box corner": (ik.Sphere((1, 1, 1), 0.1), ik.Box(np.eye(4), (1, 1, 1)), -0.1,
                              None),
    "sphere at a box's centre": (ik.Sphere((0, 0, 0), 0.1), ik.Box(np.eye(4), (1, 2, 3)),
                                 -1.1, None),
    "capsule along a box's axis": (ik.Capsule((0, 0, -3), (0, 0, 3), 0.1),
                                   ik.Box(np.eye(4), (1, 2, 1)), -1.1, None),
    "capsule lying on a box": (ik.Capsule((-3, 0, 1.05), (3, 0, 1.05), 0.1),
                               ik.Box(np.eye(4), (1, 1, 1)), -0.05, (0, 0, -1)),
    "capsule across a box edge": (ik.Capsule((1.05, -2, 1.0), (1.05, 2, 1.0), 0.1),
                                  ik.Box(np.eye(4), (1, 1, 1)), -0.05, None),
    "sphere at a cylinder's centre": (ik.Sphere((0, 0, 0), 0.1),
                                      ik.Cylinder(np.eye(4), 1.0, 3.0), -1.1, None),
    "sphere on a cylinder's rim": (ik.Sphere((1, 0, 1), 0.1), ik.Cylinder(np.eye(4), 1.0, 2.0),
                                   -0.1, None),
    "coincident boxes": (ik.Box(np.eye(4), (1, 1, 1)), ik.Box(np.eye(4), (1, 1, 1)), -2.0, None),
    "boxes face to face": (ik.Box(np.eye(4), (1, 1, 1)), ik.Box(_at(2, 0, 0), (1, 1, 1)), 0.0,
                           (1, 0, 0)),
    "stacked cylinders": (ik.Cylinder(np.eye(4), 1.0, 2.0), ik.Cylinder(_at(0, 0, 2.5), 1.0, 2.0),
                          0.5, (0, 0, 1)),
    "box flat on the floor": (ik.Box(np.eye(4), (1, 1, 1)), ik.HalfSpace((0, 0, 1), -1.0), 0.0,
                              (0, 0, -1)),
    "tiny box far away": (ik.Box(_at(1e3, 0, 0), (1e-6, 1e-6, 1e-6)),
                          ik.Cylinder(np.eye(4), 1e-6, 1e-6), 1e3 - 2e-6, None),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_degenerate_configurations(case):
    a, b, expected, expected_normal = CASES[case]
    answer = signed_distance(a, b)
    _check_answer(a, b, answer, _tolerance(a, b))
    assert answer[0] == pytest.approx(expected, abs=_tolerance(a, b))
    if expected_normal is not None:
        np.testing.assert_allclose(answer[3], expected_normal, atol=1e-9)


def test_coaxial_cylinders_end_at_epa_capacity_close_to_the_depth():
    """The least translation is a whole circle of directions: EPA's 128 vertices get
    within 0.3% of the depth, and the answer stays a certified, consistent one."""
    for a, b, depth in ((ik.Cylinder(np.eye(4), 1.0, 2.0), ik.Cylinder(np.eye(4), 1.0, 2.0), 2.0),
                        (ik.Capsule((0, 0, -3), (0, 0, 3), 0.1),
                         ik.Cylinder(np.eye(4), 1.0, 2.0), 1.1)):
        d, pa, pb, normal = signed_distance(a, b)
        assert d == pytest.approx(-depth, rel=3e-3)
        assert d == pytest.approx(normal @ (pb - pa), abs=1e-9)


def test_two_half_spaces_are_refused():
    floor, wall = ik.HalfSpace((0, 0, 1), 0.0), ik.HalfSpace((1, 0, 0), 0.0)
    with pytest.raises(ik.InputError, match="two half-spaces"):
        signed_distance(floor, wall)
    out = np.zeros(10)
    assert not shape_distance(floor.kind, floor.row, wall.kind, wall.row, out)
    assert out[0] == -np.inf and not np.isnan(out).any()


def test_non_shapes_are_refused_by_name():
    with pytest.raises(ik.InputError, match="b must be an iksolve shape"):
        signed_distance(ik.Sphere((0, 0, 0), 1.0), (0, 0, 0))


# ----------------------------------------------------------------- properties
_COORDS = st.sampled_from((-1.0, -0.5, 0.0, 0.5, 1.0))


@st.composite
def shapes(draw, kinds=range(5)):
    """A shape of any kind, often at grid points, grid sizes and square to the axes, so
    that coincident centres, flush faces and parallel axes come up."""
    kind = draw(st.sampled_from(kinds))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if draw(st.booleans()):
        return random_shape(rng, kind)
    pose = np.eye(4)
    pose[:3, 3] = [draw(_COORDS) for _ in range(3)]
    if draw(st.booleans()):
        pose[:3, :3] = Rotation.from_euler("xyz", [draw(st.integers(0, 3)) * np.pi / 2
                                                   for _ in range(3)]).as_matrix()
    length = draw(st.sampled_from((0.0, 0.5, 1.0)))
    radius = draw(st.sampled_from((0.25, 0.5, 1.0)))
    if kind == SPHERE:
        return ik.Sphere(pose[:3, 3], radius)
    if kind == CAPSULE:
        return ik.Capsule(pose[:3, 3], pose[:3, 3] + length * pose[:3, 2], radius)
    if kind == BOX:
        return ik.Box(pose, (radius, length + 0.25, 0.5))
    if kind == CYLINDER:
        return ik.Cylinder(pose, radius, length + 0.5)
    return ik.HalfSpace(pose[:3, 2], draw(_COORDS))


def _pair_ok(a, b):
    return not (a.kind == HALF_SPACE and b.kind == HALF_SPACE)


@given(shapes(), shapes())
def test_swapping_the_shapes_mirrors_the_answer_exactly(a, b):
    if not _pair_ok(a, b) or a == b:  # a shape and its copy: no side to mirror
        return
    d, pa, pb, normal = signed_distance(a, b)
    d2, pa2, pb2, normal2 = signed_distance(b, a)
    assert np.isfinite([d, *pa, *pb, *normal]).all()
    assert d2 == d
    assert (pa2 == pb).all() and (pb2 == pa).all() and (normal2 == -normal).all()


@given(shapes(), shapes(), st.floats(0.0, 2.0))
def test_moving_b_along_the_normal_adds_to_the_distance(a, b, t):
    if not _pair_ok(a, b):
        return
    d, _, _, normal = signed_distance(a, b)
    tol = _tolerance(a, b)
    _check_answer(a, b, signed_distance(a, b), tol)
    if d > tol:
        assert signed_distance(a, _moved(b, t * normal))[0] == pytest.approx(d + t, abs=tol)


@given(shapes(), shapes(), st.integers(0, 2**32 - 1))
def test_distance_is_at_most_that_of_any_two_surface_points(a, b, seed):
    if not _pair_ok(a, b):
        return
    rng = np.random.default_rng(seed)
    d = signed_distance(a, b)[0]
    xs, ys = surface_points(a, rng, 30), surface_points(b, rng, 30)
    gaps = np.linalg.norm(xs[:, None, :] - ys[None, :, :], axis=2)
    assert d <= gaps.min() + _tolerance(a, b)


def test_surface_samples_are_on_the_surface():
    rng = np.random.default_rng(3)
    for kind in range(5):
        shape = random_shape(rng, kind)
        for p in surface_points(shape, rng, 50):
            assert abs(point_distance(shape, p)) < 1e-12


# ----------------------------------------------------------------- the derivative
def _twisted(shape, twist, step):
    """`shape` moved by the rigid motion exp(step * twist) about its own origin."""
    omega, velocity = twist[:3], twist[3:]
    centre = shape.pose[:3, 3]
    motion = np.eye(4)
    motion[:3, :3] = Rotation.from_rotvec(step * omega).as_matrix()
    motion[:3, 3] = centre + step * velocity - motion[:3, :3] @ centre
    return shape.placed(motion)


def _rate(point, centre, twist):
    """Velocity of `point` under `twist` (omega, v) about `centre`."""
    return twist[3:] + np.cross(twist[:3], point - centre)


@pytest.mark.parametrize(("ka", "kb"), PAIRS, ids=_ids(PAIRS))
def test_first_order_change_is_normal_dot_witness_velocities(ka, kb):
    """d' = normal . (v(p_b) - v(p_a)) against central differences, for random rotations
    and translations of either shape, apart and overlapping. A sample whose one-sided
    slopes differ sits on a kink (a change of nearest features, or a flat contact turned)
    and is skipped; nearly all are checked."""
    rng = np.random.default_rng(101 + 5 * ka + kb)
    iterative = (ka, kb) in ITERATIVE
    step = 1e-4 if iterative else 1e-6
    tolerance = 1e-4 if iterative else 1e-6
    checked = skipped = 0
    for trial in range(60):
        a, b = random_shape(rng, ka, 0.6), random_shape(rng, kb, 0.6)
        _, pa, pb, normal = signed_distance(a, b)
        twist = rng.normal(size=6)
        move_a = trial % 2 == 0

        def moved_distance(h, a=a, b=b, twist=twist, move_a=move_a):
            if move_a:
                return signed_distance(_twisted(a, twist, h), b)[0]
            return signed_distance(a, _twisted(b, twist, h))[0]

        centre = (a if move_a else b).pose[:3, 3]
        predicted = (-normal @ _rate(pa, centre, twist) if move_a
                     else normal @ _rate(pb, centre, twist))
        here, ahead, behind = moved_distance(0.0), moved_distance(step), moved_distance(-step)
        fd = (ahead - behind) / (2 * step)
        if abs((ahead - here) - (here - behind)) / step > 1e-2 * max(1.0, abs(fd)):
            skipped += 1  # the slopes either side differ: a kink
            continue
        checked += 1
        assert fd == pytest.approx(predicted, abs=tolerance * max(1.0, abs(fd))), trial
    assert skipped <= 6, (checked, skipped)


def test_random_poses_helper_is_rigid():
    pose = random_pose(np.random.default_rng(0), 1.0)
    np.testing.assert_allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-12)
