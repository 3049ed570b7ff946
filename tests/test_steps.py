"""The damped least-squares step against its closed form, for every shape the solvers meet."""

import numpy as np
import pytest

from iksolve.kernels.steps import damped_step


def _oracle(jac, e, damping_sq):
    """argmin |J x - e|^2 + damping_sq |x|^2 (= J^T (J J^T + damping_sq I)^-1 e), by lstsq."""
    cols = jac.shape[1]
    stacked = np.vstack([jac, np.sqrt(damping_sq) * np.eye(cols)])
    return np.linalg.lstsq(stacked, np.concatenate([e, np.zeros(cols)]), rcond=None)[0]


@pytest.mark.parametrize("rows", [1, 3, 5, 6, 7, 12])
@pytest.mark.parametrize("cols", [2, 5, 6, 7, 30])
def test_damped_step_matches_the_closed_form(rows, cols):
    rng = np.random.default_rng(rows * 100 + cols)
    for damping_sq in (1e-8, 1e-4, 1.0):
        jac, e = rng.normal(size=(rows, cols)), rng.normal(size=rows)
        np.testing.assert_allclose(damped_step(jac, e, damping_sq),
                                   _oracle(jac, e, damping_sq), rtol=1e-9, atol=1e-11)


@pytest.mark.parametrize(("rows", "cols"), [(6, 6), (6, 7), (3, 3), (3, 7)])
def test_rank_deficient_steps_fall_back_to_the_pseudo_inverse(rows, cols):
    rng = np.random.default_rng(cols)
    jac = rng.normal(size=(rows, 2)) @ rng.normal(size=(2, cols))  # J J^T singular
    e = jac @ rng.normal(size=cols)  # reachable: the minimum-norm step reaches it
    step = damped_step(jac, e, 1e-300)
    assert np.all(np.isfinite(step))
    np.testing.assert_allclose(jac @ step, e, atol=1e-9)
    np.testing.assert_allclose(step, np.linalg.pinv(jac) @ e, atol=1e-9)


@pytest.mark.parametrize("angle", [0.0, 1e-4, 0.02, 1.0, 2.5, 3.1])
def test_screw_targets_are_the_point_velocity_of_the_pose_error_twist(angle):
    from scipy.linalg import logm
    from scipy.spatial.transform import Rotation

    from iksolve.kernels.goals import POSE, POSITION
    from iksolve.kernels.solve import _screw_targets

    rng = np.random.default_rng(int(angle * 1000))
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = Rotation.random(random_state=3).as_matrix(), rng.normal(size=3)
    axis = rng.normal(size=3)
    turn = Rotation.from_rotvec(angle * axis / np.linalg.norm(axis)).as_matrix()
    goal = np.eye(4)
    goal[:3, :3], goal[:3, 3] = turn @ T[:3, :3], rng.normal(size=3)
    weight = 2.5
    p, phi = T[:3, 3], Rotation.from_matrix(turn).as_rotvec()
    # a position goal first: its rows stay, the pose goal's rows start at 3
    target = np.concatenate([[0.1, 0.2, 0.3], weight * (goal[:3, 3] - p), weight * phi])
    goal_int = np.array([[POSITION, 0, -1], [POSE, 0, -1]])
    goal_flt = np.zeros((2, 21))
    goal_flt[:, 18] = (1.0, weight)
    rows = np.array([0, 3, 9])
    got = target.copy()
    _screw_targets(got, goal_int, goal_flt, rows)
    twist = np.real(logm(goal @ np.linalg.inv(T)))  # the oracle: a matrix logarithm
    omega = np.array([twist[2, 1], twist[0, 2], twist[1, 0]])
    expected = weight * (twist[:3, 3] + np.cross(omega, p))  # the velocity of the point p
    np.testing.assert_allclose(omega, phi, atol=1e-9)
    np.testing.assert_allclose(got[3:6], expected, rtol=1e-7, atol=1e-9)
    np.testing.assert_array_equal(got[:3], target[:3])
    np.testing.assert_array_equal(got[6:], target[6:])
