"""Tests of iksolve.geometry against independent oracles (scipy Rotation, plain NumPy)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from iksolve.errors import InputError
from iksolve.geometry import (
    align_axis_angle,
    matrix_to_quat,
    matrix_to_rotvec,
    point_plane_distance,
    quat_conjugate,
    quat_multiply,
    quat_to_matrix,
    quat_to_rotvec,
    rotvec_to_matrix,
    rotvec_to_quat,
    rpy_to_matrix,
    skew,
    triangle_area,
    triangle_normal,
)

settings.register_profile("geometry", max_examples=60, deadline=None)
settings.load_profile("geometry")

# ------------------------------------------------------------------------------------------
# strategies and helpers
# ------------------------------------------------------------------------------------------

coord = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)
vec3 = arrays(np.float64, (3,), elements=coord)


@st.composite
def unit_vectors(draw: st.DrawFn) -> np.ndarray:
    v = draw(arrays(np.float64, (3,), elements=st.floats(-1.0, 1.0)))
    n = np.linalg.norm(v)
    if n < 1e-3:
        v, n = np.array([0.0, 0.0, 1.0]), 1.0
    return v / n


@st.composite
def rotvecs(draw: st.DrawFn, max_angle: float = np.pi - 1e-6) -> np.ndarray:
    axis = draw(unit_vectors())
    angle = draw(st.floats(0.0, max_angle))
    return axis * angle


@st.composite
def quats(draw: st.DrawFn) -> np.ndarray:
    q = draw(arrays(np.float64, (4,), elements=st.floats(-2.0, 2.0)))
    if np.linalg.norm(q) < 1e-3:
        q = np.array([1.0, 0.0, 0.0, 0.0])
    return q


def to_scipy(q_wxyz: np.ndarray) -> Rotation:
    q = np.asarray(q_wxyz, dtype=float)
    return Rotation.from_quat(np.concatenate([q[..., 1:], q[..., :1]], axis=-1))


def from_scipy_quat(r: Rotation) -> np.ndarray:
    q = r.as_quat()
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def assert_quat_close(a: np.ndarray, b: np.ndarray, atol: float = 1e-12) -> None:
    """Quaternions equal up to sign, row by row."""
    a = np.asarray(a).reshape(-1, 4)
    b = np.asarray(b).reshape(-1, 4)
    err = np.minimum(np.abs(a - b).max(axis=-1), np.abs(a + b).max(axis=-1))
    assert err.max() <= atol, err.max()


SPECIAL_ROTVECS = [
    np.zeros(3),
    np.array([1e-12, 0.0, 0.0]),
    np.array([0.0, -1e-12, 3e-13]),
    np.array([np.pi, 0.0, 0.0]),
    np.array([0.0, np.pi, 0.0]),
    np.array([0.0, 0.0, -np.pi]),
    np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0) * np.pi,
    np.array([1.0, -2.0, 3.0]) / np.sqrt(14.0) * (np.pi - 1e-9),
    np.array([0.0, 0.0, np.pi / 2]),
    np.array([3.0, -4.0, 12.0]),  # angle 13 > 2 pi
]


# ------------------------------------------------------------------------------------------
# rotation conversions vs scipy
# ------------------------------------------------------------------------------------------


@given(rotvecs(max_angle=20.0))
def test_rotvec_to_matrix_matches_scipy(v):
    got = rotvec_to_matrix(v)
    assert got.shape == (3, 3)
    np.testing.assert_allclose(got, Rotation.from_rotvec(v).as_matrix(), atol=1e-12)


@given(vec3)
def test_rpy_to_matrix_is_scipy_s_extrinsic_xyz(rpy):
    np.testing.assert_allclose(rpy_to_matrix(rpy), Rotation.from_euler("xyz", rpy).as_matrix(),
                               atol=1e-12)


def test_rpy_to_matrix_batches_and_names_bad_input():
    angles = np.random.default_rng(2).uniform(-4.0, 4.0, (2, 5, 3))
    batch = rpy_to_matrix(angles)
    assert batch.shape == (2, 5, 3, 3)
    np.testing.assert_allclose(batch[1, 3], rpy_to_matrix(angles[1, 3]), atol=0)
    with pytest.raises(InputError, match="rpy must have shape"):
        rpy_to_matrix([0.1, 0.2])
    with pytest.raises(InputError, match="rpy must be finite"):
        rpy_to_matrix([0.1, np.nan, 0.0])


@pytest.mark.parametrize("v", SPECIAL_ROTVECS)
def test_conversions_special_cases_match_scipy(v):
    ref = Rotation.from_rotvec(v)
    m = ref.as_matrix()
    np.testing.assert_allclose(rotvec_to_matrix(v), m, atol=1e-12)
    assert_quat_close(rotvec_to_quat(v), from_scipy_quat(ref))
    assert_quat_close(matrix_to_quat(m), from_scipy_quat(ref))
    np.testing.assert_allclose(Rotation.from_rotvec(matrix_to_rotvec(m)).as_matrix(), m, atol=1e-12)
    q = from_scipy_quat(ref)
    np.testing.assert_allclose(quat_to_matrix(q), m, atol=1e-12)
    np.testing.assert_allclose(Rotation.from_rotvec(quat_to_rotvec(q)).as_matrix(), m, atol=1e-12)


@given(rotvecs())
def test_matrix_to_rotvec_matches_scipy(v):
    m = Rotation.from_rotvec(v).as_matrix()
    got = matrix_to_rotvec(m)
    assert got.shape == (3,)
    assert np.linalg.norm(got) <= np.pi + 1e-12
    np.testing.assert_allclose(got, Rotation.from_matrix(m).as_rotvec(), atol=1e-9)
    np.testing.assert_allclose(Rotation.from_rotvec(got).as_matrix(), m, atol=1e-12)


@given(rotvecs(max_angle=20.0))
def test_rotvec_to_quat_matches_scipy(v):
    got = rotvec_to_quat(v)
    assert got.shape == (4,)
    assert abs(np.linalg.norm(got) - 1.0) < 1e-12
    assert_quat_close(got, from_scipy_quat(Rotation.from_rotvec(v)))


@given(quats())
def test_quat_to_rotvec_matches_scipy(q):
    got = quat_to_rotvec(q)
    assert got.shape == (3,)
    assert np.linalg.norm(got) <= np.pi + 1e-12
    ref = to_scipy(q).as_matrix()
    np.testing.assert_allclose(Rotation.from_rotvec(got).as_matrix(), ref, atol=1e-12)


@given(quats())
def test_quat_to_matrix_matches_scipy(q):
    got = quat_to_matrix(q)
    assert got.shape == (3, 3)
    np.testing.assert_allclose(got, to_scipy(q).as_matrix(), atol=1e-12)


@given(quats())
def test_matrix_to_quat_matches_scipy(q):
    m = to_scipy(q).as_matrix()
    got = matrix_to_quat(m)
    assert got.shape == (4,)
    assert got[0] >= 0.0
    assert abs(np.linalg.norm(got) - 1.0) < 1e-12
    assert_quat_close(got, q / np.linalg.norm(q), atol=1e-12)


@given(quats(), quats())
def test_quat_multiply_matches_matrix_product_and_scipy(a, b):
    ab = quat_multiply(a, b)
    assert ab.shape == (4,)
    assert abs(np.linalg.norm(ab) - 1.0) < 1e-12
    np.testing.assert_allclose(
        quat_to_matrix(ab), quat_to_matrix(a) @ quat_to_matrix(b), atol=1e-12
    )
    np.testing.assert_allclose(
        quat_to_matrix(ab), (to_scipy(a) * to_scipy(b)).as_matrix(), atol=1e-12
    )


@given(quats())
def test_quat_conjugate_is_inverse(q):
    c = quat_conjugate(q)
    np.testing.assert_allclose(quat_to_matrix(c), quat_to_matrix(q).T, atol=1e-12)
    assert_quat_close(quat_multiply(q, c), np.array([1.0, 0.0, 0.0, 0.0]))


def test_quat_multiply_hand_case():
    # 90 deg about z after 90 deg about x
    qx = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0])
    qz = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    got = quat_multiply(qz, qx)
    np.testing.assert_allclose(got, [0.5, 0.5, 0.5, 0.5], atol=1e-15)


def test_quaternions_are_normalised():
    q = np.array([2.0, 0.0, 0.0, 2.0])
    np.testing.assert_allclose(quat_to_matrix(q), quat_to_matrix(q / np.linalg.norm(q)))
    np.testing.assert_allclose(quat_conjugate(q), [np.sqrt(0.5), 0, 0, -np.sqrt(0.5)])
    np.testing.assert_allclose(np.linalg.norm(quat_multiply(q, 3 * q)), 1.0)


@pytest.mark.parametrize("scale", [1e-200, 1e-300, 1e200, 1e300])
def test_tiny_and_huge_quaternions_do_not_give_nan(scale):
    q = scale * np.array([1.0, 2.0, -2.0, 4.0])
    ref = to_scipy(q / np.abs(q).max()).as_matrix()
    np.testing.assert_allclose(quat_to_matrix(q), ref, atol=1e-12)
    rv = quat_to_rotvec(q)
    assert np.isfinite(rv).all()
    np.testing.assert_allclose(Rotation.from_rotvec(rv).as_matrix(), ref, atol=1e-12)


# ------------------------------------------------------------------------------------------
# round trips
# ------------------------------------------------------------------------------------------


@given(rotvecs(max_angle=np.pi - 1e-9))
def test_rotvec_matrix_round_trip(v):
    back = matrix_to_rotvec(rotvec_to_matrix(v))
    np.testing.assert_allclose(back, v, atol=1e-12)


@given(rotvecs(max_angle=np.pi - 1e-9))
def test_rotvec_quat_round_trip(v):
    np.testing.assert_allclose(quat_to_rotvec(rotvec_to_quat(v)), v, atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, 1e-300, 1e-12, 1e-9, 1e-6, 1.0, np.pi - 1e-6, np.pi - 1e-9])
def test_round_trip_tiny_and_near_pi_angles(angle):
    axis = np.array([2.0, -1.0, 0.5]) / np.linalg.norm([2.0, -1.0, 0.5])
    v = axis * angle
    back = matrix_to_rotvec(rotvec_to_matrix(v))
    # relative accuracy for tiny angles, absolute elsewhere
    assert np.abs(back - v).max() <= 1e-9 * angle + 1e-13
    back_q = quat_to_rotvec(rotvec_to_quat(v))
    assert np.abs(back_q - v).max() <= 1e-12 * angle + 1e-15


@given(quats())
def test_quat_matrix_round_trip(q):
    assert_quat_close(matrix_to_quat(quat_to_matrix(q)), q / np.linalg.norm(q), atol=1e-12)


# ------------------------------------------------------------------------------------------
# batching
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("batch", [(5,), (2, 4), (1, 3, 2)])
def test_batched_conversions_equal_per_row(batch):
    rng = np.random.default_rng(7)
    v = rng.normal(size=(*batch, 3))
    q = rng.normal(size=(*batch, 4))
    q2 = rng.normal(size=(*batch, 4))
    m = rotvec_to_matrix(v)
    assert m.shape == (*batch, 3, 3)
    cases = [
        (rotvec_to_matrix, (v,), (3, 3)),
        (rotvec_to_quat, (v,), (4,)),
        (quat_to_rotvec, (q,), (3,)),
        (quat_to_matrix, (q,), (3, 3)),
        (quat_conjugate, (q,), (4,)),
        (matrix_to_rotvec, (m,), (3,)),
        (matrix_to_quat, (m,), (4,)),
        (quat_multiply, (q, q2), (4,)),
        (skew, (v,), (3, 3)),
    ]
    for fn, args, tail in cases:
        out = fn(*args)
        assert out.shape == (*batch, *tail), fn.__name__
        for idx in np.ndindex(*batch):
            np.testing.assert_array_equal(out[idx], fn(*(a[idx] for a in args)), fn.__name__)


def test_batched_matches_scipy():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(2, 4, 3))
    ref = Rotation.from_rotvec(v.reshape(-1, 3))
    np.testing.assert_allclose(rotvec_to_matrix(v), ref.as_matrix().reshape(2, 4, 3, 3), atol=1e-12)
    assert_quat_close(matrix_to_quat(ref.as_matrix().reshape(2, 4, 3, 3)), from_scipy_quat(ref))


def test_quat_multiply_broadcasts():
    rng = np.random.default_rng(5)
    a = rng.normal(size=(4,))
    b = rng.normal(size=(3, 2, 4))
    out = quat_multiply(a, b)
    assert out.shape == (3, 2, 4)
    for idx in np.ndindex(3, 2):
        np.testing.assert_array_equal(out[idx], quat_multiply(a, b[idx]))


def test_empty_batch():
    assert rotvec_to_matrix(np.zeros((0, 3))).shape == (0, 3, 3)
    assert quat_to_rotvec(np.zeros((2, 0, 4))).shape == (2, 0, 3)
    assert matrix_to_quat(np.zeros((0, 3, 3))).shape == (0, 4)


def test_accepts_lists_ints_and_float32():
    np.testing.assert_array_equal(rotvec_to_matrix([0, 0, 0]), np.eye(3))
    out = quat_to_matrix(np.array([1, 0, 0, 0], dtype=np.float32))
    assert out.dtype == np.float64
    np.testing.assert_array_equal(out, np.eye(3))


# ------------------------------------------------------------------------------------------
# skew
# ------------------------------------------------------------------------------------------


@given(vec3, vec3)
def test_skew_is_cross_product(v, w):
    s = skew(v)
    np.testing.assert_allclose(s @ w, np.cross(v, w), atol=1e-12)
    np.testing.assert_array_equal(s, -s.T)


# ------------------------------------------------------------------------------------------
# align_axis_angle
# ------------------------------------------------------------------------------------------


def check_aligns(heading, target, atol=1e-12):
    axis, angle = align_axis_angle(heading, target)
    assert isinstance(angle, float)
    assert axis.shape == (3,)
    assert abs(np.linalg.norm(axis) - 1.0) < 1e-12
    assert 0.0 <= angle <= np.pi
    h = np.asarray(heading, dtype=float) / np.linalg.norm(heading)
    t = np.asarray(target, dtype=float) / np.linalg.norm(target)
    np.testing.assert_allclose(rotvec_to_matrix(axis * angle) @ h, t, atol=atol)
    # independent oracle for the angle
    cos = np.clip(h @ t, -1.0, 1.0)
    assert abs(angle - np.arccos(cos)) < 1e-6
    return axis, angle


@given(unit_vectors(), unit_vectors(), st.floats(0.01, 100.0), st.floats(0.01, 100.0))
def test_align_rotates_heading_onto_target(h, t, sh, st_):
    axis, angle = check_aligns(h * sh, t * st_)
    if np.linalg.norm(np.cross(h, t)) > 1e-6:
        np.testing.assert_allclose(axis, np.cross(h, t) / np.linalg.norm(np.cross(h, t)), atol=1e-9)


@given(unit_vectors(), st.floats(0.01, 100.0))
def test_align_parallel(h, scale):
    axis, angle = check_aligns(h, h * scale)
    assert angle == 0.0
    assert abs(axis @ h) < 1e-12


@given(unit_vectors(), st.floats(0.01, 100.0))
def test_align_antiparallel(h, scale):
    axis, angle = check_aligns(h, -h * scale)
    assert angle == np.pi
    assert abs(axis @ h) < 1e-12


@pytest.mark.parametrize("heading", list(np.eye(3)) + list(-np.eye(3)) + [np.ones(3)])
def test_align_parallel_antiparallel_coordinate_axes(heading):
    axis, angle = check_aligns(heading, heading)
    assert angle == 0.0
    axis, angle = check_aligns(heading, -heading)
    assert angle == np.pi
    assert abs(axis @ heading) < 1e-12


def test_align_documented_fallback_axis():
    axis, angle = align_axis_angle([1.0, 0.0, 0.0], [-2.0, 0.0, 0.0])
    assert angle == np.pi
    np.testing.assert_array_equal(axis, [0.0, 0.0, 1.0])  # x cross y
    axis, angle = align_axis_angle([0.0, 0.0, 3.0], [0.0, 0.0, 1.0])
    assert angle == 0.0
    np.testing.assert_array_equal(axis, [0.0, 1.0, 0.0])  # z cross x


@pytest.mark.parametrize("eps", [1e-4, 1e-8, 1e-10, 1e-11, 1e-13, 1e-15])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_align_nearly_parallel_and_antiparallel(eps, sign):
    rng = np.random.default_rng(11)
    for _ in range(20):
        h = rng.normal(size=3)
        h /= np.linalg.norm(h)
        p = np.cross(h, rng.normal(size=3))
        p /= np.linalg.norm(p)
        t = sign * h + eps * p
        check_aligns(h, t, atol=1e-11)


def test_align_hand_case():
    axis, angle = align_axis_angle([1.0, 0.0, 0.0], [0.0, 5.0, 0.0])
    np.testing.assert_allclose(axis, [0.0, 0.0, 1.0])
    assert angle == pytest.approx(np.pi / 2)


# ------------------------------------------------------------------------------------------
# planes and triangles
# ------------------------------------------------------------------------------------------


def test_point_plane_distance_hand_case():
    d = point_plane_distance([1.0, 2.0, 3.0], [7.0, -4.0, 1.0], [0.0, 0.0, 5.0])
    assert isinstance(d, float)
    assert d == pytest.approx(2.0)
    assert point_plane_distance([1.0, 2.0, 3.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]) == (
        pytest.approx(-2.0)
    )
    # plane x + y = 0 through the origin, point (1, 1, 9): distance sqrt(2)
    d = point_plane_distance([1.0, 1.0, 9.0], [0.0, 0.0, 0.0], [3.0, 3.0, 0.0])
    assert d == pytest.approx(np.sqrt(2.0))


@given(vec3, vec3, vec3)
def test_point_plane_distance_projection(p, p0, n):
    if np.linalg.norm(n) < 1e-3:
        n = np.array([0.0, 1.0, 0.0])
    d = point_plane_distance(p, p0, n)
    u = n / np.linalg.norm(n)
    foot = p - d * u
    # the foot of the perpendicular lies on the plane, and |d| is the distance to it
    assert abs((foot - p0) @ u) < 1e-9
    assert abs(abs(d) - np.linalg.norm(p - foot)) < 1e-9
    # scaling the normal by a positive factor changes nothing; flipping it flips the sign
    assert point_plane_distance(p, p0, 7.5 * n) == pytest.approx(d, abs=1e-9)
    assert point_plane_distance(p, p0, -n) == pytest.approx(-d, abs=1e-9)


def test_point_plane_distance_batched():
    rng = np.random.default_rng(2)
    pts = rng.normal(size=(6, 3))
    p0, n = rng.normal(size=3), rng.normal(size=3)
    d = point_plane_distance(pts, p0, n)
    assert isinstance(d, np.ndarray)
    assert d.shape == (6,)
    for i in range(6):
        assert d[i] == pytest.approx(point_plane_distance(pts[i], p0, n), abs=1e-14)
    assert point_plane_distance(rng.normal(size=(2, 4, 3)), p0, n).shape == (2, 4)


def test_point_plane_distance_tiny_normal():
    assert point_plane_distance([0.0, 0.0, 2.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1e-310]) == 2.0


@given(vec3, vec3, vec3)
def test_triangle_area_and_normal_vs_cross(a, b, c):
    cr = np.cross(b - a, c - a)
    area = triangle_area(a, b, c)
    assert isinstance(area, float)
    assert area == pytest.approx(0.5 * np.linalg.norm(cr), rel=1e-9, abs=1e-12)
    longest = max(np.linalg.norm(b - a), np.linalg.norm(c - a), np.linalg.norm(c - b))
    if np.linalg.norm(cr) > 1e-6 * max(longest, 1.0) ** 2:
        n = triangle_normal(a, b, c)
        assert n.shape == (3,)
        np.testing.assert_allclose(n, cr / np.linalg.norm(cr), atol=1e-9)
        np.testing.assert_allclose(triangle_normal(a, c, b), -n, atol=1e-9)
        np.testing.assert_allclose(triangle_normal(b, c, a), n, atol=1e-9)


def test_triangle_hand_case():
    a, b, c = [0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 3.0, 0.0]
    np.testing.assert_array_equal(triangle_normal(a, b, c), [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(triangle_normal(a, c, b), [0.0, 0.0, -1.0])
    assert triangle_area(a, b, c) == 3.0


def test_triangle_area_degenerate_is_zero():
    assert triangle_area([1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]) == 0.0
    assert triangle_area([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]) == 0.0


def test_triangle_overflow_raises_instead_of_inf_or_nan():
    with pytest.raises(InputError, match=r"too large"):
        triangle_normal([-1.7e308, 0, 0], [1.7e308, 0, 0], [0, 1, 0])
    with pytest.raises(InputError, match=r"too large"):
        triangle_area([0, 0, 0], [1e300, 0, 0], [0, 1e300, 0])


def test_triangle_huge_and_tiny_coordinates():
    s = 1e150
    np.testing.assert_allclose(
        triangle_normal([0, 0, 0], [s, 0, 0], [0, s, 0]), [0.0, 0.0, 1.0], atol=1e-15
    )
    s = 1e-200
    np.testing.assert_allclose(
        triangle_normal([0, 0, 0], [s, 0, 0], [0, s, 0]), [0.0, 0.0, 1.0], atol=1e-15
    )


# ------------------------------------------------------------------------------------------
# errors
# ------------------------------------------------------------------------------------------

NAN3 = [0.0, np.nan, 1.0]
INF4 = [1.0, 0.0, np.inf, 0.0]
GOOD_R = Rotation.from_rotvec([0.1, 0.2, 0.3]).as_matrix()


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: rotvec_to_matrix(NAN3), "rotvec"),
        (lambda: rotvec_to_quat([NAN3, NAN3]), "rotvec"),
        (lambda: quat_to_matrix(INF4), "quat"),
        (lambda: quat_to_rotvec(INF4), "quat"),
        (lambda: quat_conjugate(INF4), "quat"),
        (lambda: quat_multiply(INF4, [1, 0, 0, 0]), "a"),
        (lambda: quat_multiply([1, 0, 0, 0], INF4), "b"),
        (lambda: matrix_to_quat(np.full((3, 3), np.nan)), "matrix"),
        (lambda: matrix_to_rotvec(np.full((3, 3), np.nan)), "matrix"),
        (lambda: skew(NAN3), "v"),
        (lambda: point_plane_distance(NAN3, [0, 0, 0], [0, 0, 1]), "point"),
        (lambda: point_plane_distance([0, 0, 0], NAN3, [0, 0, 1]), "plane_point"),
        (lambda: point_plane_distance([0, 0, 0], [0, 0, 0], NAN3), "plane_normal"),
        (lambda: triangle_normal(NAN3, [1, 0, 0], [0, 1, 0]), "a"),
        (lambda: triangle_area([0, 0, 0], NAN3, [0, 1, 0]), "b"),
        (lambda: triangle_area([0, 0, 0], [1, 0, 0], NAN3), "c"),
        (lambda: align_axis_angle(NAN3, [1, 0, 0]), "heading"),
        (lambda: align_axis_angle([1, 0, 0], NAN3), "target"),
    ],
)
def test_non_finite_input_raises(call, name):
    with pytest.raises(InputError, match=rf"^{name} must be finite"):
        call()


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: rotvec_to_matrix([1.0, 2.0]), "rotvec"),
        (lambda: rotvec_to_matrix(1.0), "rotvec"),
        (lambda: rotvec_to_quat(np.zeros((3, 4))), "rotvec"),
        (lambda: quat_to_matrix([1.0, 0.0, 0.0]), "quat"),
        (lambda: quat_to_rotvec(np.zeros((4, 3))), "quat"),
        (lambda: quat_multiply([1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]), "a"),
        (lambda: quat_multiply([1.0, 0.0, 0.0, 0.0], np.eye(3)), "b"),
        (lambda: matrix_to_quat(np.eye(4)), "matrix"),
        (lambda: matrix_to_rotvec(np.zeros(9)), "matrix"),
        (lambda: skew([1.0, 2.0, 3.0, 4.0]), "v"),
        (lambda: point_plane_distance([1.0, 2.0], [0, 0, 0], [0, 0, 1]), "point"),
        (lambda: point_plane_distance([0, 0, 0], np.zeros((2, 3)), [0, 0, 1]), "plane_point"),
        (lambda: point_plane_distance([0, 0, 0], [0, 0, 0], [0, 1]), "plane_normal"),
        (lambda: triangle_normal(np.zeros((2, 3)), [1, 0, 0], [0, 1, 0]), "a"),
        (lambda: triangle_area([0, 0, 0], [1, 0], [0, 1, 0]), "b"),
        (lambda: align_axis_angle([1, 0, 0], [[1, 0, 0]]), "target"),
    ],
)
def test_wrong_shape_raises(call, name):
    with pytest.raises(InputError, match=rf"^{name} must have shape"):
        call()


@pytest.mark.parametrize(
    "value", ["abc", ["1", "2", "3"], [1j, 0, 0], [None, 0, 0], [[1, 2], [3]], {"a": 1}]
)
def test_non_numeric_input_raises(value):
    with pytest.raises(InputError, match=r"^rotvec must be an array of real numbers"):
        rotvec_to_matrix(value)


def test_zero_plane_normal_raises():
    with pytest.raises(InputError, match=r"^plane_normal must be a non-zero 3-vector"):
        point_plane_distance([1, 2, 3], [0, 0, 0], [0, 0, 0])


@pytest.mark.parametrize(
    "abc",
    [
        ([1, 2, 3], [1, 2, 3], [1, 2, 3]),
        ([0, 0, 0], [1, 1, 1], [2, 2, 2]),
        ([0, 0, 0], [1, 0, 0], [1, 0, 0]),
        ([0, 0, 0], [1, 0, 0], [0.5, 1e-14, 0]),
    ],
)
def test_degenerate_triangle_raises(abc):
    with pytest.raises(InputError, match=r"^a, b, c form a degenerate triangle"):
        triangle_normal(*abc)


@pytest.mark.parametrize(
    ("heading", "target", "name"),
    [([0, 0, 0], [1, 0, 0], "heading"), ([1, 0, 0], [0.0, 0.0, 0.0], "target")],
)
def test_zero_direction_raises(heading, target, name):
    with pytest.raises(InputError, match=rf"^{name} must be a non-zero 3-vector"):
        align_axis_angle(heading, target)


@pytest.mark.parametrize(
    "fn", [quat_to_matrix, quat_to_rotvec, quat_conjugate, lambda q: quat_multiply(q, q)]
)
def test_zero_quaternion_raises(fn):
    with pytest.raises(InputError, match=r"must be a non-zero quaternion"):
        fn([0.0, 0.0, 0.0, 0.0])


def test_zero_quaternion_in_batch_names_index():
    q = np.ones((2, 3, 4))
    q[1, 2] = 0.0
    with pytest.raises(InputError, match=r"^quat\[1, 2\] must be a non-zero quaternion"):
        quat_to_matrix(q)


@pytest.mark.parametrize(
    ("matrix", "why"),
    [
        (2.0 * np.eye(3), "R\\^T R"),
        (GOOD_R + 1e-4, "R\\^T R"),
        (np.zeros((3, 3)), "R\\^T R"),
        (np.diag([1.0, 1.0, -1.0]), "negative"),
        (-np.eye(3), "negative"),
        (GOOD_R @ np.diag([-1.0, 1.0, 1.0]), "negative"),
    ],
)
@pytest.mark.parametrize("fn", [matrix_to_quat, matrix_to_rotvec])
def test_non_rotation_matrix_raises(fn, matrix, why):
    with pytest.raises(InputError, match=rf"^matrix is not a rotation matrix.*{why}"):
        fn(matrix)


def test_non_rotation_matrix_in_batch_names_index():
    m = np.stack([GOOD_R, GOOD_R, np.diag([1.0, -1.0, 1.0])])
    with pytest.raises(InputError, match=r"^matrix\[2\] is not a rotation matrix"):
        matrix_to_quat(m)


def test_nearly_orthonormal_matrix_accepted():
    m = GOOD_R + 1e-9
    np.testing.assert_allclose(quat_to_matrix(matrix_to_quat(m)), GOOD_R, atol=1e-8)


def test_broadcast_mismatch_raises():
    with pytest.raises(InputError, match=r"^a and b batch shapes do not broadcast"):
        quat_multiply(np.ones((2, 4)), np.ones((3, 4)))


def test_overflowing_rotvec_raises_instead_of_nan():
    with pytest.raises(InputError, match=r"^rotvec is too large"):
        rotvec_to_matrix([1e300, 0.0, 0.0])


def test_overflowing_plane_distance_raises_instead_of_nan():
    with pytest.raises(InputError, match=r"too large"):
        point_plane_distance([1.7e308, 0, 0], [-1.7e308, 0, 0], [1, 1, 0])


def test_input_error_is_value_error():
    with pytest.raises(ValueError):
        rotvec_to_matrix([np.nan, 0, 0])
