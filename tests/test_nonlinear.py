"""solve_nonlinear: the IK step rules on generic least-squares problems."""

import re
import time

import numpy as np
import pytest

from iksolve.errors import InputError
from iksolve.solvers.nonlinear import METHODS, STATUSES, NonlinearResult, solve_nonlinear


def rosenbrock(x):
    return np.array([10.0 * (x[1] - x[0] ** 2), 1.0 - x[0]])


def rosenbrock_jacobian(x):
    return np.array([[-20.0 * x[0], 10.0], [-1.0, 0.0]])


def circle_line(x):
    """x^2 + y^2 and y - x: with target (4, 1), a circle of radius 2 meets the line y = x + 1."""
    return np.array([x[0] ** 2 + x[1] ** 2, x[1] - x[0]])


def circle_line_jacobian(x):
    return np.array([[2.0 * x[0], 2.0 * x[1]], [-1.0, 1.0]])


def freudenstein_roth(x):
    """Solution (5, 4); a local minimum near (11.41, -0.897) with cost 24.49."""
    return np.array([-13.0 + x[0] + ((5.0 - x[1]) * x[1] - 2.0) * x[1],
                     -29.0 + x[0] + ((x[1] + 1.0) * x[1] - 14.0) * x[1]])


def freudenstein_roth_jacobian(x):
    return np.array([[1.0, 10.0 * x[1] - 3.0 * x[1] ** 2 - 2.0],
                     [1.0, 3.0 * x[1] ** 2 + 2.0 * x[1] - 14.0]])


T = np.linspace(0.0, 1.0, 20)
A_TRUE, B_TRUE = 2.5, -1.3
Y = A_TRUE * np.exp(B_TRUE * T)


def exponential(p):
    return p[0] * np.exp(p[1] * T)


def exponential_jacobian(p):
    return np.column_stack([np.exp(p[1] * T), p[0] * T * np.exp(p[1] * T)])


C_MILD = np.array([0.3, -0.7, 1.1])


def mild(x):
    """x + 0.1 sin(x), a well-conditioned square system (J close to the identity)."""
    return x + 0.1 * np.sin(x)


def mild_jacobian(x):
    return np.diag(1.0 + 0.1 * np.cos(x))


def shifted(x):
    return x - np.array([2.0, -3.0])


def identity_jacobian(x):
    return np.eye(x.shape[0])


def check_result(result, f, target):
    """Invariants every result satisfies, whatever the method."""
    assert isinstance(result, NonlinearResult)
    assert result.status in STATUSES
    assert np.all(np.isfinite(result.x))
    assert np.all(np.isfinite(result.history))
    assert result.history.shape == (result.iterations + 1,)
    residual = float(np.max(np.abs(f(result.x) - target)))
    assert result.residual == pytest.approx(residual, abs=1e-15)
    assert result.success == (result.status == "converged")


@pytest.mark.parametrize("method", ["lm", "dls"])
def test_rosenbrock_from_the_classic_start(method):
    result = solve_nonlinear(rosenbrock, rosenbrock_jacobian, [-1.2, 1.0], method=method)
    check_result(result, rosenbrock, np.zeros(2))
    assert result.success and result.status == "converged"
    assert result.residual <= 1e-10
    assert np.allclose(result.x, [1.0, 1.0], atol=1e-9)
    assert result.method == method


def test_circle_meets_line_by_the_inverse():
    target = np.array([4.0, 1.0])
    result = solve_nonlinear(circle_line, circle_line_jacobian, [1.0, 1.0], target=target,
                             method="inverse")
    check_result(result, circle_line, target)
    root = (np.sqrt(7.0) - 1.0) / 2.0
    assert result.success
    assert np.allclose(result.x, [root, root + 1.0], atol=1e-10)
    assert result.iterations <= 8  # Newton: quadratic convergence


@pytest.mark.parametrize("method", ["lm", "pinv", "cg"])
def test_exponential_curve_fit(method):
    result = solve_nonlinear(exponential, exponential_jacobian, [1.0, 0.0], target=Y,
                             method=method, tolerance=1e-12)
    check_result(result, exponential, Y)
    assert result.success
    assert abs(result.x[0] - A_TRUE) <= 1e-8
    assert abs(result.x[1] - B_TRUE) <= 1e-8


@pytest.mark.parametrize("method", ["transpose", "sdls"])
def test_well_conditioned_square_system(method):
    result = solve_nonlinear(mild, mild_jacobian, np.zeros(3), target=C_MILD, method=method,
                             max_iterations=200)
    check_result(result, mild, C_MILD)
    assert result.success
    assert np.max(np.abs(mild(result.x) - C_MILD)) <= 1e-10


def test_inconsistent_linear_system_stops_at_the_least_squares_answer():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(6, 3)), rng.normal(size=6)
    result = solve_nonlinear(lambda x: a @ x, lambda x: a, np.zeros(3), target=b,
                             method="pinv")
    check_result(result, lambda x: a @ x, b)
    assert result.status == "local_minimum" and not result.success
    assert np.allclose(result.x, np.linalg.lstsq(a, b, rcond=None)[0], atol=1e-10)


def test_bounded_rosenbrock_ends_on_the_bound():
    calls = []

    def f(x):
        calls.append(x.copy())
        return rosenbrock(x)

    lower, upper = np.array([-2.0, -2.0]), np.array([0.5, 10.0])
    result = solve_nonlinear(f, rosenbrock_jacobian, [-1.2, 1.0], lower=lower, upper=upper)
    check_result(result, rosenbrock, np.zeros(2))
    assert result.status == "local_minimum" and not result.success
    assert result.x[0] == 0.5  # the unconstrained optimum x0 = 1 lies outside the box
    assert result.x[1] == pytest.approx(0.25, abs=1e-7)  # cost-based stop: ~sqrt(eps) in x
    assert all(np.all((x >= lower) & (x <= upper)) for x in calls)


@pytest.mark.parametrize("method", METHODS)
def test_every_method_keeps_within_the_box(method):
    calls = []

    def f(x):
        calls.append(x.copy())
        return shifted(x)

    lower, upper = -np.ones(2), np.ones(2)
    result = solve_nonlinear(f, identity_jacobian, [0.2, 0.3], method=method,
                             lower=lower, upper=upper)
    check_result(result, shifted, np.zeros(2))
    assert result.status == "local_minimum"
    assert np.array_equal(result.x, [1.0, -1.0])
    assert all(np.all((x >= lower) & (x <= upper)) for x in calls)


def test_start_outside_the_box_is_clamped():
    seen = []

    def f(x):
        seen.append(x.copy())
        return shifted(x)

    x0 = np.array([5.0, -5.0])
    result = solve_nonlinear(f, identity_jacobian, x0, lower=[-1.0, -4.0], upper=[3.0, 4.0])
    assert np.array_equal(seen[0], [3.0, -4.0])
    assert np.array_equal(x0, [5.0, -5.0])  # the caller's array is not modified
    assert result.success and np.allclose(result.x, [2.0, -3.0])


def test_infinite_bounds_leave_a_coordinate_free():
    result = solve_nonlinear(shifted, identity_jacobian, [0.0, 0.0], lower=[-np.inf, 0.0],
                             upper=[np.inf, np.inf])
    assert np.allclose(result.x, [2.0, 0.0])
    assert result.status == "local_minimum"


@pytest.mark.parametrize("start", [[0.5, -2.0], [15.0, -2.0]])
def test_lm_cost_never_increases(start):
    result = solve_nonlinear(freudenstein_roth, freudenstein_roth_jacobian, start,
                             max_iterations=300)
    check_result(result, freudenstein_roth, np.zeros(2))
    steps = np.diff(result.history)
    assert np.all(steps <= 0.0)
    assert np.any(steps == 0.0)  # some trials were rejected
    assert result.status == "local_minimum"
    assert np.allclose(result.x, [11.4128, -0.896805], atol=1e-3)


def test_lm_cost_never_increases_on_rosenbrock():
    result = solve_nonlinear(rosenbrock, rosenbrock_jacobian, [-1.2, 1.0], damping=1e-4)
    assert result.success
    assert np.all(np.diff(result.history) <= 0.0)


def test_time_limit_is_honoured():
    def slow(x):
        time.sleep(0.01)
        return x - 1.0

    limit = 0.2
    start = time.perf_counter()
    result = solve_nonlinear(slow, identity_jacobian, np.zeros(2), method="dls",
                             damping=100.0, time_limit=limit, max_iterations=10_000)
    elapsed = time.perf_counter() - start
    assert result.status == "time_limit" and not result.success
    assert 0 < result.iterations < 10_000
    assert elapsed < limit + 0.5
    assert np.all(np.diff(result.history) < 0.0)


def test_zero_time_limit_takes_no_step():
    result = solve_nonlinear(shifted, identity_jacobian, [0.0, 0.0], time_limit=0.0)
    assert result.status == "time_limit"
    assert result.iterations == 0
    assert np.array_equal(result.x, [0.0, 0.0])


def test_max_step_clamps_each_step():
    calls = []

    def f(x):
        calls.append(x.copy())
        return x - 5.0

    result = solve_nonlinear(f, identity_jacobian, [0.0, 1.0], method="dls", max_step=0.1,
                             max_iterations=3)
    assert result.status == "max_iterations" and result.iterations == 3
    assert np.max(np.abs(np.diff(calls, axis=0))) == pytest.approx(0.1)
    assert np.allclose(result.x, [0.3, 1.24])  # dx scaled as a whole: direction kept


def test_converged_start_evaluates_no_jacobian():
    def never(x):
        raise AssertionError("jacobian must not be called")

    result = solve_nonlinear(shifted, never, [2.0, -3.0])
    assert result.success and result.iterations == 0
    assert result.history.shape == (1,) and result.history[0] == 0.0


def test_same_answer_twice():
    first = solve_nonlinear(freudenstein_roth, freudenstein_roth_jacobian, [6.0, 3.0])
    second = solve_nonlinear(freudenstein_roth, freudenstein_roth_jacobian, [6.0, 3.0])
    assert first.success
    assert np.array_equal(first.x, second.x)
    assert np.array_equal(first.history, second.history)
    assert first.iterations == second.iterations and first.status == second.status


def test_lm_damping_growth_stops_at_a_local_minimum():
    result = solve_nonlinear(lambda x: np.array([x[0] ** 2 + 1.0]),
                             lambda x: np.array([[2.0 * x[0]]]), [0.0], method="lm")
    assert result.status == "local_minimum"
    assert result.iterations == 0  # J^T e = 0: the step is zero


GOOD = {"f": rosenbrock, "jacobian": rosenbrock_jacobian, "x0": [-1.2, 1.0]}


@pytest.mark.parametrize(("changes", "message"), [
    ({"x0": [[1.0, 2.0]]}, "x0 must have shape (n,) with n >= 1, got shape (1, 2)"),
    ({"x0": []}, "x0 must have shape"),
    ({"x0": [np.nan, 1.0]}, "x0 contains NaN or inf at index 0"),
    ({"x0": [1.0, np.inf]}, "x0 contains NaN or inf at index 1"),
    ({"x0": ["a", "b"]}, "x0 must be a 1-D array of numbers"),
    ({"target": [0.0, 0.0, 0.0]}, "target must have shape (2,), got shape (3,)"),
    ({"target": [0.0, np.inf]}, "target contains NaN or inf"),
    ({"lower": [0.0]}, "lower must have shape (2,), got shape (1,)"),
    ({"upper": [0.0, np.nan]}, "upper contains NaN at index 1"),
    ({"lower": [0.0, np.inf]}, "lower must not contain +inf"),
    ({"upper": [-np.inf, 0.0]}, "upper must not contain -inf"),
    ({"lower": [0.0, 2.0], "upper": [1.0, 1.0]}, "lower must be <= upper"),
    ({"method": "newton"}, "unknown method 'newton'"),
    ({"tolerance": -1e-3}, "tolerance must be finite and >= 0"),
    ({"tolerance": np.nan}, "tolerance must be"),
    ({"max_iterations": 0}, "max_iterations must be an integer >= 1"),
    ({"max_iterations": 2.5}, "max_iterations must be an integer"),
    ({"max_iterations": True}, "max_iterations must be an integer"),
    ({"max_step": 0.0}, "max_step must be finite and > 0"),
    ({"damping": -1.0}, "damping must be finite and >= 0"),
    ({"damping": "big"}, "damping must be a number"),
    ({"time_limit": -1.0}, "time_limit must be >= 0"),
    ({"min_progress": -1.0}, "min_progress must be"),
    ({"stall_iterations": 0}, "stall_iterations must be an integer >= 1"),
    ({"pinv_cut": 1.5}, "pinv_cut must be < 1"),
    ({"cg_iterations": 0}, "cg_iterations must be an integer >= 1"),
    ({"f": None}, "f must be callable"),
    ({"jacobian": 3.0}, "jacobian must be callable"),
    ({"f": lambda x: x[:, None]}, "f(x) returned shape (2, 1), expected (m,) with m >= 1"),
    ({"f": lambda x: np.array([np.nan, 0.0])}, "f(x) returned NaN or inf"),
    ({"f": lambda x: ["a", "b"]}, "f(x) returned list, not an array of numbers"),
    ({"f": lambda x: np.ones(3)}, "jacobian(x) returned shape (2, 2), expected (3, 2)"),
    ({"jacobian": lambda x: np.full((2, 2), np.inf)}, "jacobian(x) returned NaN or inf"),
    ({"method": "inverse", "f": lambda x: np.zeros(3),
      "jacobian": lambda x: np.zeros((3, 2))}, "method 'inverse' needs a square system"),
])
def test_bad_inputs_name_the_argument(changes, message):
    with pytest.raises(InputError, match=re.escape(message)):
        solve_nonlinear(**{**GOOD, **changes})


def test_jacobian_shape_message_is_exact():
    with pytest.raises(InputError) as info:
        solve_nonlinear(lambda x: x, lambda x: np.zeros((2, 3)), np.ones(3))
    assert str(info.value) == "jacobian(x) returned shape (2, 3), expected (3, 3)"


def test_non_finite_f_later_in_the_solve_raises_instead_of_returning_nan():
    def f(x):
        return x - 5.0 if x[0] <= 1.0 else np.full(1, np.nan)

    with pytest.raises(InputError, match=re.escape("f(x) returned NaN or inf at x = [5.0")):
        solve_nonlinear(f, identity_jacobian, [0.0], method="pinv")


def test_f_changing_its_length_is_caught():
    sizes = iter([2, 3])
    with pytest.raises(InputError, match=re.escape("f(x) returned shape (3,), expected (2,)")):
        solve_nonlinear(lambda x: np.ones(next(sizes)), identity_jacobian, [0.0, 0.0],
                        method="pinv")
