"""The Panda of example-robot-data with its own meshes and SRDF: pinocchio + coal as the oracle.

iksolve checks capsules fitted around the meshes (`Model.collision_shapes`); the oracle
checks the meshes themselves, loaded by pinocchio, with the SRDF's pairs removed.
"""

import importlib.metadata
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest

import iksolve as ik

ROOT = Path(importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots/panda_description"))
URDF, SRDF = ROOT / "urdf" / "panda.urdf", ROOT / "srdf" / "panda.srdf"


class Oracle:
    """The Panda's collision meshes in pinocchio: self-collisions and distances to a sphere."""

    def __init__(self, model: ik.Model):
        self.pin = pin.buildModelFromUrdf(str(URDF))
        self.geom = pin.buildGeomFromUrdf(self.pin, str(URDF), pin.COLLISION,
                                          package_dirs=[str(ROOT.parents[2])])
        self.geom.addAllCollisionPairs()
        pin.removeCollisionPairs(self.pin, self.geom, str(SRDF))
        self.data, self.geom_data = self.pin.createData(), self.geom.createData()
        names = list(self.pin.names)[1:]
        self.index = [model.dof_names.index(n if n in model.dof_names else "panda_finger_joint1")
                      for n in names]  # the second finger mimics the first

    def place(self, q: np.ndarray) -> None:
        pin.updateGeometryPlacements(self.pin, self.data, self.geom, self.geom_data,
                                     q[self.index])

    def self_collides(self, q: np.ndarray) -> bool:
        self.place(q)
        return bool(pin.computeCollisions(self.geom, self.geom_data, False))

    def distance_to_sphere(self, q: np.ndarray, sphere: ik.Sphere) -> float:
        """Least distance of the moving links' meshes to the sphere (link0 is fixed)."""
        self.place(q)
        ball, at = coal.Sphere(sphere.radius), coal.Transform3s(np.eye(3), sphere.center)
        least = np.inf
        for k, obj in enumerate(self.geom.geometryObjects):
            if obj.name.startswith("panda_link0"):
                continue
            placement = self.geom_data.oMg[k]
            result = coal.DistanceResult()
            coal.distance(obj.geometry, coal.Transform3s(placement.rotation,
                                                         placement.translation),
                          ball, at, coal.DistanceRequest(), result)
            least = min(least, result.min_distance)
        return least


@pytest.fixture(scope="module")
def panda(tmp_path_factory):
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("IKSOLVE_CACHE_DIR", str(tmp_path_factory.mktemp("fits")))
        model = ik.load(URDF, srdf=SRDF)
        model = model.with_collision_shapes(model.collision_shapes, replace=True)  # fit once
        yield model, Oracle(model)


def _free_pose_goals(model, oracle, count, seed):
    """Flange poses of random configurations whose meshes do not touch each other."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        q = model.random_configuration(rng)
        if not oracle.self_collides(q):
            out.append(model.fk(q)["panda_hand"])
    return out


def test_answers_that_claim_success_do_not_penetrate_the_real_meshes(panda):
    model, oracle = panda
    reached = 0
    for target in _free_pose_goals(model, oracle, 15, seed=3):
        result = ik.solve(model, [ik.Pose("panda_hand", target)], self_collision=True)
        if result.success:
            assert result.min_distance >= 0.0
            assert not oracle.self_collides(result.q)
        reached += result.success
    assert reached >= 13


def test_an_obstacle_where_a_plain_answer_goes_is_avoided_by_the_meshes(panda):
    model, oracle = panda
    avoided = 0
    for target in _free_pose_goals(model, oracle, 8, seed=5):
        plain = ik.solve(model, [ik.Pose("panda_hand", target)])
        sphere = ik.Sphere(model.fk(plain.q)["panda_link4"][:3, 3], 0.05)
        assert oracle.distance_to_sphere(plain.q, sphere) < 0.0  # the plain elbow is in it
        result = ik.solve(model, [ik.Pose("panda_hand", target)], obstacles=[sphere],
                          self_collision=True, margin=0.01)
        if result.success:
            assert oracle.distance_to_sphere(result.q, sphere) >= 0.01 - 1e-6
            assert not oracle.self_collides(result.q)
        avoided += result.success
    assert avoided >= 6
