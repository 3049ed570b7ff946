"""solve_batch: many targets at once, the same answers as single solves, honest rows."""

import numpy as np
import pytest

import iksolve as ik
from iksolve.figures import arm7

ARM = arm7()


def _poses(count, seed):
    rng = np.random.default_rng(seed)
    return np.stack([ARM.fk(ARM.random_configuration(rng))["flange"] for _ in range(count)])


def test_pose_batch_rows_are_true_and_within_limits():
    targets = _poses(200, seed=1)
    batch = ik.solve_batch(ARM, "flange", targets)
    assert batch.q.shape == (200, 7) and len(batch) == 200
    assert batch.success.mean() >= 0.99
    for i in range(0, 200, 7):
        reached = ARM.fk(batch.q[i])["flange"]
        err = np.linalg.norm(reached[:3, 3] - targets[i][:3, 3])
        assert abs(err - batch.position_error[i]) < 1e-9
        assert batch.success[i] == (err <= 1e-4 and batch.angle_error[i] <= 1e-3)
        assert ARM.within_limits(batch.q[i])
    assert set(batch.status) <= {"converged", "local_minimum", "max_iterations", "time_limit"}
    assert np.all((batch.status == "converged") == batch.success)


def test_first_row_matches_a_single_solve():
    targets = _poses(3, seed=2)
    batch = ik.solve_batch(ARM, "flange", targets, method="lm")
    single = ik.solve(ARM, [ik.Pose("flange", targets[0])], method="lm")
    np.testing.assert_array_equal(batch.q[0], single.q)
    assert batch.iterations[0] == single.iterations


def test_batch_is_repeatable():
    targets = _poses(50, seed=3)[:, :3, 3]
    first = ik.solve_batch(ARM, "flange", targets)
    second = ik.solve_batch(ARM, "flange", targets)
    np.testing.assert_array_equal(first.q, second.q)


def test_trajectory_warm_starts_follow_a_smooth_path():
    path_q = np.linspace(ARM.rest_pose(), ARM.rest_pose() + 0.4, 60)
    targets = np.stack([ARM.fk(q)["flange"] for q in path_q])
    warm = ik.solve_batch(ARM, "flange", targets, trajectory=True, restarts=0)
    cold = ik.solve_batch(ARM, "flange", targets, restarts=0)
    assert warm.success.all()
    assert warm.iterations.sum() < cold.iterations.sum()
    steps = np.abs(np.diff(warm.q, axis=0)).max()
    assert steps < 0.2  # no jumps between neighbouring answers


def test_per_target_starts():
    targets = _poses(10, seed=4)
    starts = np.stack([ARM.random_configuration(s) for s in range(10)])
    batch = ik.solve_batch(ARM, "flange", targets, q0=starts, restarts=0)
    single = ik.solve(ARM, [ik.Pose("flange", targets[5])], q0=starts[5], restarts=0, seed=5)
    np.testing.assert_array_equal(batch.q[5], single.q)


@pytest.mark.parametrize(
    ("targets", "kwargs", "match"),
    [
        (np.zeros((4, 2)), {}, "shape"),
        (np.array([[0.3, 0, 0.5], [np.nan, 0, 0]]), {}, r"targets\[1\]"),
        (np.zeros((0, 3)), {}, "empty"),
        (np.tile(np.eye(4), (2, 1, 1)) * np.array([1, 1, 2, 1])[None, :, None], {},
         "rotation"),
        (np.stack([np.eye(4), np.eye(4).T + np.eye(4, k=-3)]), {},
         r"targets\[1\] last row must be \(0, 0, 0, 1\)"),
        (np.zeros((2, 3)), {"method": "ccd"}, "method"),
        (np.zeros((2, 3)), {"q0": np.zeros((3, 7))}, "q0"),
        (np.zeros((2, 3)), {"tolerance": -1}, "tolerance"),
    ],
)
def test_bad_batches_name_the_argument(targets, kwargs, match):
    with pytest.raises(ik.InputError, match=match):
        ik.solve_batch(ARM, "flange", targets, **kwargs)
