"""FK, Jacobians and integration checked against an independent formulation."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numba import njit

import iksolve as ik
from iksolve.kernels.trig import cos_sin
from reference import numeric_jacobian, reference_fk
from strategies import JOINT_KINDS, random_models


@given(random_models(), st.integers(0, 2**31))
def test_fk_matches_reference(model, seed):
    q = model.random_configuration(seed)
    fk = model.fk(q)
    ref = reference_fk(model, q)
    for name in model.joint_names:
        np.testing.assert_allclose(fk[name], ref[name], atol=1e-12)


@njit
def _cos_sin_of(x):
    out = np.empty((x.shape[0], 2))
    for i in range(x.shape[0]):
        out[i, 0], out[i, 1] = cos_sin(x[i])
    return out


@pytest.mark.parametrize("bound", [1.0, 4.0, 100.0, 1e5, 1e9])
def test_cos_sin_is_within_two_ulp_of_numpy(bound):
    rng = np.random.default_rng(int(bound) % 1000)
    x = rng.uniform(-bound, bound, 200_000)
    got = _cos_sin_of(x)
    for k, want in enumerate((np.cos(x), np.sin(x))):
        # ulp of the values near 1 in size; near their zeros, of 2^-53 (the reduced angle's)
        assert np.all(np.abs(got[:, k] - want) <= 2.0 * np.spacing(np.maximum(np.abs(want), 0.5)))


def test_cos_sin_at_quadrant_edges_and_special_values():
    x = np.array([0.0, -0.0, np.pi / 4, np.pi / 2, -np.pi / 2, np.pi, -np.pi, 1.5 * np.pi,
                  2 * np.pi, 1e5, -1e5, 1e5 + 1.0, 1e300])
    got = _cos_sin_of(x)
    np.testing.assert_allclose(got[:, 0], np.cos(x), rtol=0, atol=4.5e-16)
    np.testing.assert_allclose(got[:, 1], np.sin(x), rtol=0, atol=4.5e-16)
    assert np.isnan(_cos_sin_of(np.array([np.inf, -np.inf, np.nan]))).all()


@given(random_models(), st.integers(0, 2**31))
def test_jacobian_matches_central_differences(model, seed):
    rng = np.random.default_rng(seed)
    q = model.random_configuration(rng)
    for effector in model.effector_names:
        point = rng.uniform(-0.3, 0.3, 3)
        analytic = model.jacobian(q, effector, point=point)
        numeric = numeric_jacobian(model, q, effector, point)
        np.testing.assert_allclose(analytic, numeric, atol=2e-6, err_msg=effector)


@pytest.mark.parametrize("kind", JOINT_KINDS)
def test_every_joint_type_jacobian(kind):
    """Each joint type alone, deep in a chain, so no type escapes the random draws."""
    from strategies import make_joint

    rng = np.random.default_rng(7)
    builder = ik.ModelBuilder()
    builder.add("base", ik.Hinge((0, 1, 0)), offset=(0.1, 0.2, 0.3))
    builder.add("mid", make_joint(kind, rng, ["base"]), parent="base", offset=(0.3, 0, 0.1))
    builder.add("tip", ik.Ball(), parent="mid", offset=(0, 0.4, 0))
    model = builder.build()
    q = model.random_configuration(3)
    point = np.array([0.1, -0.2, 0.05])
    np.testing.assert_allclose(model.jacobian(q, "tip", point), numeric_jacobian(
        model, q, "tip", point), atol=2e-6)


def test_jacobian_column_is_axis_cross_lever_arm():
    """A hinge about z at the origin moving a point at (1, 0, 0): column [0 1 0 | 0 0 1]."""
    builder = ik.ModelBuilder()
    builder.add("hinge", ik.Hinge((0, 0, 1)))
    builder.add("tip", parent="hinge", offset=(1, 0, 0))
    model = builder.build()
    np.testing.assert_allclose(model.jacobian([0.0], "tip")[:, 0], [0, 1, 0, 0, 0, 1])
    np.testing.assert_allclose(model.jacobian([np.pi / 2], "tip")[:, 0], [-1, 0, 0, 0, 0, 1],
                               atol=1e-15)


@given(random_models(kinds=("spherical", "free", "hinge")), st.integers(0, 2**31))
def test_quaternions_stay_unit_and_difference_inverts_integrate(model, seed):
    rng = np.random.default_rng(seed)
    q0 = model.random_configuration(rng)
    q = q0
    for _ in range(20):
        q = model.integrate(q, rng.normal(scale=2.0, size=model.dof_count))
    for qi in model._quat_q:
        assert abs(np.linalg.norm(q[qi:qi + 4]) - 1.0) < 1e-12
    dq = model.difference(q, q0)
    back = model.fk(model.integrate(q0, dq))
    for name, transform in model.fk(q).items():
        np.testing.assert_allclose(back[name], transform, atol=1e-9)


def test_random_configuration_within_limits_and_repeatable():
    builder = ik.ModelBuilder()
    builder.add("a", ik.Hinge(lower=-0.2, upper=0.3))
    builder.add("b", ik.Prismatic(lower=0.5), parent="a")
    builder.add("c", ik.Ball(lower=(-1, 0, 0), upper=(1, 0, 0.5)), parent="b")
    builder.add("d", ik.Spherical(), parent="c")
    model = builder.build()
    qs = [model.random_configuration(s) for s in range(200)]
    for q in qs:
        assert model.within_limits(q)
    np.testing.assert_array_equal(model.random_configuration(5), qs[5])
    assert np.ptp([q[0] for q in qs]) > 0.4  # actually spreads over the hinge range


def test_rest_pose_is_clamped_to_limits():
    builder = ik.ModelBuilder()
    builder.add("knee", ik.Ball(lower=(-2, 0, 0), upper=(0, 0, 0), rest=(-3, 1, 2)))
    np.testing.assert_array_equal(builder.build().rest_pose(), [-2, 0, 0])


def test_active_dofs_chain_between_frames():
    builder = ik.ModelBuilder()
    builder.add("root", ik.Free())
    builder.add("hip", ik.Ball(), parent="root")
    builder.add("knee", ik.Hinge(), parent="hip")
    builder.add("other", ik.Hinge(), parent="root")
    model = builder.build()
    assert model.active_dofs("knee").tolist() == [True] * 10 + [False]
    assert model.active_dofs("knee", base="root").tolist() == [False] * 6 + [True] * 4 + [False]
    assert model.active_dofs(frozen=["hip"]).sum() == 8
    q = model.random_configuration(0)
    jac = model.jacobian(q, "knee", active=model.active_dofs("knee", base="root"))
    assert np.all(jac[:, :6] == 0) and np.any(jac[:, 6:10] != 0)
    with pytest.raises(ik.InputError, match="base"):
        model.active_dofs("other", base="hip")


def test_dof_names_and_sizes():
    builder = ik.ModelBuilder()
    builder.add("pelvis", ik.Free())
    builder.add("spine", ik.Ball("zxy", intrinsic=True), parent="pelvis")
    builder.add("neck", ik.Spherical(), parent="spine")
    builder.add("jaw", ik.Hinge(name="jaw_open"), parent="neck")
    model = builder.build()
    assert model.config_size == 7 + 3 + 4 + 1
    assert model.dof_count == 6 + 3 + 3 + 1
    assert model.dof_names == ("pelvis.x", "pelvis.y", "pelvis.z", "pelvis.rx", "pelvis.ry",
                               "pelvis.rz", "spine.z", "spine.x", "spine.y", "neck.rx",
                               "neck.ry", "neck.rz", "jaw_open")
    assert model.joint_names == ("pelvis", "spine", "neck", "jaw")
    assert len(model.lower) == len(model.upper) == model.config_size


def test_builder_orders_parents_first_depth_first():
    builder = ik.ModelBuilder()
    builder.add("hand", parent="arm")
    builder.add("root")
    builder.add("leg", parent="root")
    builder.add("arm", parent="root")
    assert builder.build().joint_names == ("root", "leg", "arm", "hand")


@pytest.mark.parametrize(
    ("make", "error", "match"),
    [
        (lambda: ik.Hinge(lower=1.0, upper=0.0), ik.ModelError, "lower > upper"),
        (lambda: ik.Hinge(axis=(0, 0, 0)), ik.ModelError, "axis"),
        (lambda: ik.Ball(order="xxz"), ik.ModelError, "order"),
        (lambda: ik.Ball(rest=(0, np.nan, 0)), ik.ModelError, "NaN"),
        (lambda: ik.Spherical(rest=(0, 0, 0, 0)), ik.ModelError, "quaternion"),
        (lambda: ik.Custom(lambda q: np.ones((4, 4)), 1), ik.ModelError, "rigid"),
        (lambda: ik.Custom(lambda q: np.eye(3), 1), ik.ModelError, "4x4"),
    ],
)
def test_bad_joints_raise_model_error(make, error, match):
    with pytest.raises(error, match=match):
        make()


def test_bad_trees_raise_model_error():
    builder = ik.ModelBuilder()
    builder.add("a", parent="b")
    builder.add("b", parent="a")
    with pytest.raises(ik.ModelError, match="loop"):
        builder.build()
    builder = ik.ModelBuilder()
    builder.add("a", parent="roo")
    with pytest.raises(ik.ModelError, match="unknown parent"):
        builder.build()
    builder = ik.ModelBuilder()
    builder.add("a")
    with pytest.raises(ik.ModelError, match="twice"):
        builder.add("a")
    with pytest.raises(ik.ModelError, match="rotation"):
        builder.add("b", rotation=np.diag([1.0, 1.0, -1.0]))
    builder = ik.ModelBuilder()
    builder.add("m", ik.Mimic("nothing"))
    with pytest.raises(ik.ModelError, match="unknown frame"):
        builder.build()


def test_bad_calls_raise_input_error_naming_the_argument():
    builder = ik.ModelBuilder()
    builder.add("shoulder", ik.Ball())
    builder.add("elbow", ik.Hinge(), parent="shoulder", offset=(0, -0.3, 0))
    model = builder.build()
    q = model.rest_pose()
    with pytest.raises(ik.InputError, match=r"q must have shape \(4,\)"):
        model.fk(np.zeros(3))
    with pytest.raises(ik.InputError, match="q contains NaN"):
        model.fk([0, np.nan, 0, 0])
    with pytest.raises(ik.InputError, match="did you mean 'elbow'"):
        model.jacobian(q, "elbo")
    with pytest.raises(ik.InputError, match="point"):
        model.jacobian(q, "elbow", point=(1, 2))
    with pytest.raises(ik.InputError, match="dq"):
        model.integrate(q, [np.inf, 0, 0, 0])


def test_channel_joint_names_and_order():
    builder = ik.ModelBuilder()
    builder.add("Hips", ik.Channels(["Xposition", "Yposition", "Zposition", "Zrotation",
                                     "Xrotation", "Yrotation"]))
    model = builder.build()
    assert model.dof_names[0] == "Hips.Xposition" and model.dof_names[3] == "Hips.Zrotation"
    q = np.array([1.0, 2.0, 3.0, 0.3, -0.2, 0.5])
    expected = np.eye(4)
    expected[:3, 3] = q[:3]
    from scipy.spatial.transform import Rotation

    expected[:3, :3] = Rotation.from_euler("ZXY", q[3:]).as_matrix()
    np.testing.assert_allclose(model.fk(q)["Hips"], expected, atol=1e-12)
    with pytest.raises(ik.ModelError, match="unknown channels"):
        ik.Channels(["Wrotation"])
