"""A figure's own collision shapes: .skel boxes, BVH bones; which frame pairs to check."""

import numpy as np
import pytest

import iksolve as ik
from iksolve.collision_pairs import candidate_pairs, prune_pairs
from iksolve.io.figure_shapes import BONE_RADIUS


# ----------------------------------------------------------------- .skel and BVH
def test_skel_boxes_are_boxes_in_the_joints_frame(shared_data):
    model = ik.load(shared_data / "skel" / "test.skel")
    shapes = model.collision_shapes
    assert list(shapes) == list(model.joint_names)
    for node in model.nodes:
        (box,) = shapes[node.name]
        low, high = node.box
        assert isinstance(box, ik.Box) and np.array_equal(box.pose[:3, :3], np.eye(3))
        assert np.allclose(box.pose[:3, 3], (low + high) / 2)
        assert np.allclose(box.half_extents, (high - low) / 2)
    assert shapes["root"][0].half_extents.tolist() == pytest.approx([0.2, 0.3, 0.15])
    dragon = ik.load(shared_data / "skel" / "dragon.skel")
    assert len(dragon.collision_shapes) == len(dragon.joint_names) == 81


def test_skel_default_swapped_and_flat_boxes():
    model = ik.io.read_skel("balljoint r {\n balljoint a { boxmin 0 0 0 boxmax 1 -2 3 }\n"
                            " balljoint flat { boxmin 0 0 0 boxmax 1 0 1 }\n}\n")
    shapes = model.collision_shapes
    assert shapes["r"][0].half_extents.tolist() == pytest.approx([0.1, 0.1, 0.1])
    assert shapes["a"][0].half_extents.tolist() == [0.5, 1.0, 1.5]
    assert shapes["a"][0].pose[:3, 3].tolist() == [0.5, -1.0, 1.5]
    assert "flat" not in shapes


def test_bvh_bones_are_capsules_from_the_joint_to_each_child(shared_data):
    model = ik.load(shared_data / "bvh" / "cmu_12_01_walk.bvh")
    shapes = model.collision_shapes
    children = {name: [] for name in model.joint_names}
    for node in model.nodes:
        if node.parent >= 0:
            children[model.joint_names[node.parent]].append(node.origin[:3, 3])
    for name, ends in children.items():
        bones = [end for end in ends if np.linalg.norm(end) > 0]
        assert len(shapes.get(name, ())) == len(bones), name
        for capsule, end in zip(shapes.get(name, ()), bones, strict=True):
            assert np.allclose(capsule.p0, 0, atol=1e-12) and np.allclose(capsule.p1, end)
            assert capsule.radius == pytest.approx(BONE_RADIUS * np.linalg.norm(end))
    assert "Hips" not in shapes  # its children sit at its origin
    assert "LeftToeBase" in shapes and "LeftToeBase_end" not in shapes  # an End Site's bone
    assert BONE_RADIUS == 0.15


# ----------------------------------------------------------------- self-collision pairs
def test_candidate_pairs_pass_through_frames_without_shapes():
    # 0 root (shapes) - 1 (no shapes, hinge) - 2 (shapes) ; 1 - 3 (shapes); 0 - 4 fixed - 5
    parents = [-1, 0, 1, 1, 0, 4]
    rigid = [False, False, False, False, True, False]
    shaped = [True, False, True, True, True, True]
    pairs = candidate_pairs(parents, rigid, shaped)
    # 2 and 3 hang from a shapeless 1, so 0, 2 and 3 are adjacent to each other; 4 is one
    # body with 0 (so also adjacent to 2 and 3); 5 hangs from that body
    assert pairs == [(2, 5), (3, 5)]


def test_prune_pairs_drops_pairs_touching_always_or_never():
    pairs = [("a", "b"), ("a", "c"), ("b", "c")]
    configurations = np.linspace(0, 1, 100)[:, None]

    def distance(q, asked):
        assert asked == pairs
        return np.array([-1.0, 1.0, 0.5 - q[0]])  # always, never, half the time

    assert prune_pairs(pairs, distance, configurations) == (("b", "c"),)
    with pytest.raises(ik.InputError, match="distances"):
        prune_pairs(pairs, lambda q, asked: np.zeros(2), configurations)
    with pytest.raises(ik.InputError, match="configurations"):
        prune_pairs(pairs, distance, np.zeros((0, 1)))
