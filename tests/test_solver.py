"""`ik.Solver`: the plan made once gives what `ik.solve` / `ik.solve_batch` give, shares safely."""

import pickle
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import iksolve as ik
from iksolve.figures import arm6, arm7, humanoid
from iksolve.solvers import METHOD_NAMES
from iksolve.solvers.jacobian import METHODS as COMPILED
from small_figures import two_legs

ARM = arm7()


def _pose_goals(model, effector, count, seed):
    rng = np.random.default_rng(seed)
    return [ik.Pose(effector, model.fk(model.random_configuration(rng))[effector])
            for _ in range(count)]


def _same(a, b):
    assert a.status == b.status and a.success == b.success and a.method == b.method
    assert a.iterations == b.iterations and a.restarts == b.restarts
    assert np.array_equal(a.q, b.q)
    assert np.array_equal(a.history, b.history)
    assert np.array_equal(a.goal_errors, b.goal_errors)


@pytest.mark.parametrize("method", METHOD_NAMES)
def test_solver_solve_equals_solve_for_every_method(method):
    model, effector = ARM, "flange"
    if method == "analytic":
        model, effector = two_legs(ik.Fixed()), "foot_l"
    target = model.fk(model.random_configuration(3))[effector][:3, 3]
    goals = [ik.Position(effector, target)]
    if method == "inverse":  # a square system: a pose on a 6-DOF chain
        model = arm6()
        goals = _pose_goals(model, "tool", 1, 4)
    options = {"tolerance": 1e-5, "restarts": 2}  # (no time limit: the answers must not
    # depend on the clock, and a first call may compile)
    solver = ik.Solver(model, method, **options)
    for q0 in (None, model.random_configuration(7)):
        _same(solver.solve(goals, q0), ik.solve(model, goals, q0, method, **options))


def test_solver_with_dof_choices_equals_solve():
    legs = two_legs(ik.Fixed())
    goals = [ik.Position("foot_l", (0.1, -0.8, 0.1)), ik.Position("foot_r", (-0.1, -0.8, 0.0))]
    for arguments in ({"frozen": ["knee_l"]}, {"base": "root"},
                      {"base": "root", "separate": True},
                      {"active": np.arange(legs.dof_count) % 2 == 0},
                      {"fallback": "lbfgsb", "max_iterations": 3, "restarts": 0}):
        solver = ik.Solver(legs, "dls", **arguments)
        _same(solver.solve(goals), ik.solve(legs, goals, **arguments))


def test_solver_with_a_camera_equals_solve():
    eye = np.eye(4)
    eye[:3, 3] = (0.4, 0.1, 2.5)
    eye[:3, :3] = np.diag([1.0, -1.0, -1.0])  # looking down
    camera = ik.Camera(eye, focal=800.0)
    goals = [ik.Position("flange", (0.4, 0.1, 0.5))]
    options = {"camera": camera, "pixel_tolerance": 2.0}
    _same(ik.Solver(ARM, **options).solve(goals), ik.solve(ARM, goals, **options))


def test_solver_batch_equals_solve_batch():
    targets = np.array([g.target for g in _pose_goals(ARM, "flange", 40, 5)])
    solver = ik.Solver(ARM, "lm", tolerance=1e-5)
    for trajectory in (False, True):
        a = solver.solve_batch("flange", targets, trajectory=trajectory)
        b = ik.solve_batch(ARM, "flange", targets, method="lm", trajectory=trajectory,
                           tolerance=1e-5)
        assert a.success.all() and np.array_equal(a.q, b.q)
        assert np.array_equal(a.iterations, b.iterations) and np.array_equal(a.status, b.status)


def test_solver_batch_moves_only_its_free_dofs():
    frozen = ik.Solver(ARM, frozen=["link7"])
    points = np.array([ARM.fk(ARM.random_configuration(s))["flange"][:3, 3] for s in range(8)])
    out = frozen.solve_batch("flange", points)
    moved = ~ARM.active_dofs(frozen=["link7"])
    assert np.array_equal(out.q[:, moved], np.tile(ARM.rest_pose()[moved], (8, 1)))
    with pytest.raises(ik.InputError, match="solve_batch method"):
        ik.Solver(ARM, "ccd").solve_batch("flange", points)


def test_the_plan_is_made_once_and_visible():
    solver = ik.Solver(ARM, "lm", tolerance=1e-6)
    assert solver.options.tolerance == 1e-6
    assert solver.options.max_iterations == 30 and solver.options.restarts == 100  # per method
    assert solver.plan is not None and solver.plan.method == "lm"
    assert np.array_equal(solver.scale, 1.0 / ARM.stiffness)
    assert ik.Solver(ARM, "ccd").plan is None  # a Python family: nothing compiled to pack
    assert ik.Solver(ARM, frozen=["link7"]).plan.free == ARM.dof_count - 1


def test_solving_leaves_the_model_as_it_was():
    model = humanoid()
    before = pickle.dumps(model)
    target = model.fk(model.random_configuration(1))["hand_l"][:3, 3]
    for method in METHOD_NAMES:
        if method not in ("analytic", "inverse"):
            ik.solve(model, [ik.Position("hand_l", target)], method=method, max_iterations=5,
                     restarts=1)
    ik.Solver(model, seed=3).solve(ik.Pose("hand_l", model.fk(model.rest_pose())["hand_l"]))
    ik.solve_batch(model, "hand_l", target[None])
    assert pickle.dumps(model) == before
    clone = pickle.loads(before)
    assert np.array_equal(ik.solve(clone, ik.Position("hand_l", target)).q,
                          ik.solve(model, ik.Position("hand_l", target)).q)


def test_one_solver_shared_by_threads_answers_as_alone():
    solver = ik.Solver(ARM, "dls", tolerance=1e-6)
    goals = _pose_goals(ARM, "flange", 60, 9)
    alone = [solver.solve(goal) for goal in goals]
    with ThreadPoolExecutor(4) as pool:
        shared = list(pool.map(solver.solve, goals))
    for a, b in zip(alone, shared, strict=True):
        _same(a, b)


def test_a_caller_changing_its_mask_later_does_not_change_the_solver():
    mask = np.ones(ARM.dof_count, dtype=bool)
    solver = ik.Solver(ARM, active=mask)
    mask[:] = False
    assert solver.plan.free == ARM.dof_count


@pytest.mark.parametrize(("arguments", "message"), [
    ({"method": "newton"}, "unknown method 'newton'"),
    ({"fallback": "newton"}, "unknown fallback"),
    ({"toleranse": 1e-3}, "unknown solve option"),
    ({"tolerance": -1.0}, "tolerance must be finite and > 0"),
    ({"separate": True}, "separate=True needs base="),
    ({"base": "nowhere"}, "nowhere"),
    ({"frozen": ["nowhere"]}, "nowhere"),
    ({"active": np.ones(3, dtype=bool)}, "active must have shape"),
])
def test_bad_arguments_are_refused_when_the_solver_is_made(arguments, message):
    with pytest.raises(ik.InputError, match=message):
        ik.Solver(ARM, **arguments)


def test_compiled_methods_refuse_custom_joints_when_made():
    builder = ik.ModelBuilder()
    builder.add("bend", ik.Custom(lambda q: np.eye(4), 1))
    model = builder.build()
    for method in COMPILED:
        with pytest.raises(ik.InputError, match="custom joints"):
            ik.Solver(model, method)
    assert ik.Solver(model, "lbfgsb").plan is None


@pytest.mark.parametrize("method", ["ccd", "fabrik", "lbfgsb", "analytic"])
@pytest.mark.parametrize(("option", "value"), [("max_step", 0.01), ("target_clamp", 0.01),
                                               ("rest_weight", 0.05)])
def test_families_refuse_the_step_options_they_would_ignore(method, option, value):
    with pytest.raises(ik.InputError, match=f"method '{method}' does not take {option}="):
        ik.Solver(ARM, method, **{option: value})
    ik.Solver(ARM, "dls", **{option: value})  # the compiled loop's own options
