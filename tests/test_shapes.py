"""Collision shapes: values checked at the door, encoded rows, placement."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import iksolve as ik
from iksolve.kernels.layout import S_HALF, S_ORIGIN, S_RADIUS, S_ROTATION


def _transform(seed):
    rng = np.random.default_rng(seed)
    out = np.eye(4)
    out[:3, :3] = Rotation.random(random_state=rng).as_matrix()
    out[:3, 3] = rng.normal(size=3)
    return out


def test_each_shape_keeps_what_it_was_given():
    sphere = ik.Sphere((1, 2, 3), 0.5)
    assert sphere.center.tolist() == [1, 2, 3] and sphere.radius == 0.5
    capsule = ik.Capsule((0, 0, 0), (0.3, 0.4, 0.0), 0.1)
    np.testing.assert_allclose(capsule.p0, (0, 0, 0), atol=1e-15)
    np.testing.assert_allclose(capsule.p1, (0.3, 0.4, 0.0), atol=1e-15)
    assert capsule.row[S_HALF + 2] == pytest.approx(0.25) and capsule.radius == 0.1
    pose = _transform(1)
    box = ik.Box(pose, (0.1, 0.2, 0.3))
    np.testing.assert_allclose(box.pose, pose, atol=1e-15)
    assert box.half_extents.tolist() == [0.1, 0.2, 0.3] and box.row[S_RADIUS] == 0.0
    cylinder = ik.Cylinder(pose, radius=0.2, length=1.0)
    assert cylinder.radius == 0.2 and cylinder.length == 1.0
    floor = ik.HalfSpace((0, 0, 2), 1.5)
    np.testing.assert_allclose(floor.normal, (0, 0, 1))
    assert floor.offset == pytest.approx(1.5)
    # every core rotation is a rotation
    for shape in (sphere, capsule, box, cylinder, floor):
        rotation = shape.row[S_ROTATION:S_ROTATION + 9].reshape(3, 3)
        np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(rotation) == pytest.approx(1.0)


def test_placed_moves_the_core_by_the_transform():
    transform = _transform(2)
    capsule = ik.Capsule((0.1, 0, 0), (0.1, 0, 0.5), 0.05)
    moved = capsule.placed(transform)
    np.testing.assert_allclose(moved.p0, transform[:3, :3] @ capsule.p0 + transform[:3, 3])
    np.testing.assert_allclose(moved.p1, transform[:3, :3] @ capsule.p1 + transform[:3, 3])
    assert moved.radius == capsule.radius
    floor = ik.HalfSpace((0, 0, 1), 0.2).placed(transform)
    point = transform[:3, :3] @ (0.3, -0.2, 0.2) + transform[:3, 3]  # on the moved plane
    assert floor.normal @ point == pytest.approx(floor.offset)
    np.testing.assert_allclose(floor.normal, transform[:3, 2])


def test_shapes_are_immutable_values():
    sphere = ik.Sphere((0, 0, 0), 1.0)
    with pytest.raises(AttributeError, match="immutable"):
        sphere.radius = 2.0
    with pytest.raises(ValueError):
        sphere.row[0] = 3.0
    assert sphere == ik.Sphere((0, 0, 0), 1.0) and sphere != ik.Sphere((0, 0, 0), 2.0)
    assert len({sphere, ik.Sphere((0, 0, 0), 1.0)}) == 1
    assert sphere.row[S_ORIGIN:S_ORIGIN + 3].tolist() == [0, 0, 0]


@pytest.mark.parametrize(("make", "match"), [
    (lambda: ik.Sphere((0, 0, np.nan), 1.0), "center must be a finite 3-vector"),
    (lambda: ik.Sphere((0, 0), 1.0), "center must be a finite 3-vector"),
    (lambda: ik.Sphere((0, 0, 0), -1.0), "radius must be finite and > 0"),
    (lambda: ik.Sphere((0, 0, 0), "big"), "radius must be a number"),
    (lambda: ik.Capsule((0, 0, 0), (1, 0, 0), 0.0), "radius must be finite and > 0"),
    (lambda: ik.Box(np.eye(4), (1, 0, 1)), "half_extents must be > 0"),
    (lambda: ik.Box(np.eye(4) * 2, (1, 1, 1)), "not a rotation matrix"),
    (lambda: ik.Box(np.eye(4).T + np.eye(4, k=-3), (1, 1, 1)), "last row"),
    (lambda: ik.Box(np.eye(3), (1, 1, 1)), "finite 4x4 transform"),
    (lambda: ik.Cylinder(np.eye(4), 0.1, np.inf), "length must be finite"),
    (lambda: ik.HalfSpace((0, 0, 0), 0.0), "normal must not be zero"),
    (lambda: ik.HalfSpace((0, 0, 1), np.nan), "offset must be finite"),
])
def test_bad_sizes_and_poses_are_refused_by_name(make, match):
    with pytest.raises(ik.InputError, match=match):
        make()
