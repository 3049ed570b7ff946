"""The Jacobian solvers: reachable goals reached, limits kept, honest status, repeatable."""

import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import iksolve as ik
from iksolve.figures import arm6, arm7
from iksolve.kernels import single
from iksolve.solvers import METHOD_NAMES, STATUSES
from iksolve.solvers.memo import last_solver, memo_of
from small_figures import two_legs

ARM = arm7()


def _pose_targets(model, effector, count, seed):
    rng = np.random.default_rng(seed)
    return [model.fk(model.random_configuration(rng))[effector] for _ in range(count)]


def _within(result, tol=1e-4, angle_tol=1e-3):
    return result.position_error <= tol and result.angle_error <= angle_tol


@pytest.mark.parametrize(("method", "floor"), [("dls", 0.97), ("lm", 0.97), ("pinv", 0.9),
                                               ("cg", 0.9), ("sdls", 0.85)])
def test_pose_goals_on_the_7dof_arm(method, floor):
    targets = _pose_targets(ARM, "flange", 100, seed=11)
    successes = 0
    for target in targets:
        result = ik.solve(ARM, [ik.Pose("flange", target)], method=method)
        assert ARM.within_limits(result.q)
        assert result.success == _within(result)
        assert result.status in STATUSES
        assert (result.status == "converged") == result.success
        successes += result.success
    assert successes / len(targets) >= floor


@pytest.mark.parametrize(("method", "floor"), [("dls", 0.99), ("lm", 0.99), ("inverse", 0.97),
                                               ("pinv", 0.97), ("cg", 0.97)])
def test_pose_goals_on_the_6dof_arm(method, floor):
    arm = arm6()
    targets = _pose_targets(arm, "tool", 200, seed=12)
    results = [ik.solve(arm, [ik.Pose("tool", t)], method=method) for t in targets]
    for result in results:
        assert arm.within_limits(result.q)
        assert result.success == _within(result)
    assert np.mean([r.success for r in results]) >= floor


def test_position_goals_with_transpose():
    targets = _pose_targets(ARM, "flange", 30, seed=3)
    reached = [ik.solve(ARM, [ik.Position("flange", t[:3, 3])], method="transpose",
                        max_iterations=2000, tolerance=1e-3).success for t in targets]
    assert np.mean(reached) >= 0.8


def test_success_means_the_goal_is_met_in_forward_kinematics():
    target = _pose_targets(ARM, "flange", 1, seed=5)[0]
    result = ik.solve(ARM, [ik.Pose("flange", target)], method="lm")
    assert result.success
    reached = ARM.fk(result.q)["flange"]
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) <= 1e-4
    angle = np.linalg.norm(Rotation.from_matrix(reached[:3, :3].T @ target[:3, :3]).as_rotvec())
    assert angle <= 1e-3


def test_lm_cost_never_increases():
    for target in _pose_targets(ARM, "flange", 20, seed=8):
        result = ik.solve(ARM, [ik.Pose("flange", target)], method="lm", restarts=0)
        cost = result.history[:, 0]
        assert np.all(np.diff(cost) <= 1e-15)


def test_same_input_gives_same_answer():
    target = _pose_targets(ARM, "flange", 1, seed=9)[0]
    first = ik.solve(ARM, [ik.Pose("flange", target)], method="dls", restarts=5, seed=3)
    second = ik.solve(ARM, [ik.Pose("flange", target)], method="dls", restarts=5, seed=3)
    np.testing.assert_array_equal(first.q, second.q)
    assert first.iterations == second.iterations


def test_unreachable_goal_is_reported_honestly():
    result = ik.solve(ARM, [ik.Position("flange", (3.0, 0.0, 0.5))], method="dls")
    assert not result.success
    assert result.status in ("local_minimum", "max_iterations")
    assert np.isfinite(result.q).all() and ARM.within_limits(result.q)
    assert result.position_error > 1.5


def test_time_limit_is_honoured():
    result = ik.solve(ARM, [ik.Position("flange", (3.0, 0.0, 0.5))], method="sdls",
                      restarts=10_000, max_iterations=1000, stall_iterations=10_000,
                      time_limit=0.01)
    assert result.status == "time_limit" and not result.success
    assert result.time < 0.02


@pytest.mark.parametrize("method", ["dls", "ccd"])
def test_a_time_limit_may_bound_a_solve_of_unbounded_iterations(method):
    ik.solve(ARM, ik.Position("flange", (3.0, 0.0, 0.5)), method=method)  # loads the kernels
    result = ik.solve(ARM, ik.Position("flange", (3.0, 0.0, 0.5)), method=method,
                      max_iterations=10**10, restarts=10**6, min_progress=1e-300,
                      time_limit=0.02)
    assert result.status == "time_limit" and result.time < 0.05
    assert 0 < len(result.history) <= single.HISTORY_CAP  # the first rows kept


def test_reported_time_is_the_solve_s_own():
    goal = ik.Pose("flange", _pose_targets(ARM, "flange", 1, 3)[0])
    for _ in range(2):  # the second time by the short path of a repeated solve
        start = time.perf_counter()
        result = ik.solve(ARM, goal, restarts=3)
        wall = time.perf_counter() - start
        assert 0.0 < result.time <= wall


def test_inverse_on_a_square_system_and_error_otherwise():
    builder = ik.ModelBuilder()
    builder.add("a", ik.Hinge((0, 0, 1), lower=-3, upper=3))
    builder.add("b", ik.Hinge((0, 0, 1), lower=-3, upper=3), parent="a", offset=(1, 0, 0))
    builder.add("c", ik.Prismatic((0, 0, 1), lower=-1, upper=1), parent="b", offset=(1, 0, 0))
    model = builder.build()
    goal = ik.Position("c", model.fk([0.3, 0.5, 0.2])["c"][:3, 3])
    result = ik.solve(model, [goal], method="inverse", q0=[0.1, 0.1, 0.0])
    assert result.success
    with pytest.raises(ik.InputError, match="square"):
        ik.solve(ARM, [ik.Position("flange", (0.3, 0, 0.5))], method="inverse")


@pytest.mark.parametrize(("method", "floor"), [("dls", 28), ("lm", 28), ("cg", 28),
                                               ("pinv", 28), ("sdls", 25)])
def test_multiple_effectors_on_a_tree_with_a_quaternion_joint(method, floor):
    model = two_legs(ik.Spherical())
    rng = np.random.default_rng(4)
    reached = 0
    for _ in range(30):
        fk = model.fk(model.random_configuration(rng))
        goals = [ik.Position("foot_l", fk["foot_l"][:3, 3]),
                 ik.Position("foot_r", fk["foot_r"][:3, 3]),
                 ik.Orientation("root", fk["root"])]
        result = ik.solve(model, goals, method=method, restarts=5)
        assert model.within_limits(result.q)
        assert abs(np.linalg.norm(result.q[:4]) - 1) < 1e-12
        reached += result.success
    assert reached >= floor


def test_aim_and_distance_goals():
    aim = ik.Aim("flange", axis=(0, 0, 1), point=(0.5, 0.3, 0.1))
    result = ik.solve(ARM, [aim], method="lm")
    assert result.success
    frame = ARM.fk(result.q)["flange"]
    direction = np.array([0.5, 0.3, 0.1]) - frame[:3, 3]
    cosine = frame[:3, 2] @ direction / np.linalg.norm(direction)
    assert cosine > np.cos(1e-3)
    keep = ik.Distance("flange", 0.4, target=(0.0, 0.0, 0.333))
    result = ik.solve(ARM, [keep], method="dls")
    assert result.success
    assert abs(np.linalg.norm(ARM.fk(result.q)["flange"][:3, 3] - (0, 0, 0.333)) - 0.4) < 1e-4


def test_frozen_and_base_keep_other_dofs_still():
    target = _pose_targets(ARM, "link4", 1, seed=2)[0][:3, 3]
    start = ARM.rest_pose()
    result = ik.solve(ARM, [ik.Position("flange", target)], frozen=["link1"], q0=start)
    assert result.q[0] == start[0]
    result = ik.solve(ARM, [ik.Position("flange", target)], base="link3", q0=start)
    np.testing.assert_array_equal(result.q[:3], start[:3])


def test_rest_weight_pulls_toward_rest_without_hurting_the_goal():
    target = ARM.fk(ARM.random_configuration(1))["flange"][:3, 3]
    plain = ik.solve(ARM, [ik.Position("flange", target)], method="dls", restarts=0)
    pulled = ik.solve(ARM, [ik.Position("flange", target)], method="dls", restarts=0,
                      rest_weight=0.05, max_iterations=300)
    assert plain.success and pulled.success
    rest = ARM.rest_pose()
    assert np.linalg.norm(pulled.q - rest) < np.linalg.norm(plain.q - rest)


@given(st.sampled_from([m for m in METHOD_NAMES if m not in ("inverse", "analytic")]),
       st.integers(0, 10_000))
def test_any_method_returns_finite_q_within_limits(method, seed):
    rng = np.random.default_rng(seed)
    target = rng.uniform(-1.5, 1.5, 3)
    result = ik.solve(ARM, [ik.Position("flange", target)], method=method, max_iterations=30,
                      restarts=1, q0=ARM.random_configuration(rng))
    assert np.isfinite(result.q).all() and ARM.within_limits(result.q)
    assert result.status in STATUSES
    assert result.success == (result.position_error <= 1e-4)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(method="magic"), "unknown method"),
        (dict(tolerance=-1.0), "tolerance"),
        (dict(max_iterations=0), "max_iterations"),
        (dict(speed=3), "unknown solve option"),
        (dict(q0=np.zeros(3)), "q0"),
        (dict(q0=np.full(7, np.nan)), "q0"),
    ],
)
def test_bad_arguments_name_themselves(kwargs, match):
    with pytest.raises(ik.InputError, match=match):
        ik.solve(ARM, [ik.Position("flange", (0.3, 0, 0.5))], **kwargs)


def test_bad_goals_name_themselves():
    with pytest.raises(ik.InputError, match="target"):
        ik.Position("flange", (np.nan, 0, 0))
    with pytest.raises(ik.InputError, match="rotation"):
        ik.Orientation("flange", np.ones((3, 3)))
    with pytest.raises(ik.InputError, match="unknown frame"):
        ik.solve(ARM, [ik.Position("hand", (0.3, 0, 0.5))])
    with pytest.raises(ik.InputError, match="at least one"):
        ik.solve(ARM, [])


def test_repeated_single_goal_path_matches_the_general_one():
    goal = ik.Pose("flange", ARM.fk(ARM.random_configuration(11))["flange"])
    q0 = ARM.random_configuration(12)
    for start in (None, q0):
        ik.solve(ARM, goal, q0=start, tolerance=1e-6)  # remembers this set-up
        assert last_solver(ARM, "dls", {"tolerance": 1e-6}) is not None
        short = ik.solve(ARM, goal, q0=start, tolerance=1e-6)  # one goal: the short path
        listed = ik.solve(ARM, [goal], q0=start, tolerance=1e-6)  # the same system
        general = ik.solve(ARM, goal, q0=start, tolerance=1e-6,  # the general path: a mask
                           active=np.ones(7, dtype=bool))  # (one that frees every DOF)
        for other in (listed, general):
            assert short.success and short.status == other.status
            assert np.array_equal(short.q, other.q)
            assert short.iterations == other.iterations and short.restarts == other.restarts
            assert np.array_equal(short.history, other.history)
            assert np.array_equal(short.goal_errors, other.goal_errors)
    with pytest.raises(ik.InputError, match="q0"):  # the short path still checks q0
        ik.solve(ARM, goal, q0=np.zeros(3), tolerance=1e-6)
    for _ in range(2):  # remembered or not, inverse checks that its system is square
        with pytest.raises(ik.InputError, match="square"):
            ik.solve(ARM, goal, method="inverse")


def test_methods_taking_turns_keep_their_remembered_set_ups():
    goal = ik.Pose("flange", ARM.fk(ARM.random_configuration(13))["flange"])
    for method in ("dls", "lm", "dls"):
        ik.solve(ARM, goal, method=method, tolerance=1e-7)
    for method in ("dls", "lm"):
        assert last_solver(ARM, method, {"tolerance": 1e-7}).method == method
    assert last_solver(ARM, "lm", {"tolerance": 1e-6}) is None  # other options


def test_a_kept_result_holds_only_what_it_reports():
    kept = single.HISTORY_KEPT
    lengths = set()
    for seed in range(40):  # some need restarts
        goal = ik.Pose("flange", ARM.fk(ARM.random_configuration(seed))["flange"])
        for options in ({"tolerance": 1e-6}, {"method": "transpose", "max_iterations": kept}):
            result = ik.solve(ARM, goal, **options)
            rows = len(result.history)
            lengths.add(rows <= kept)
            assert rows == result.iterations + result.restarts + 1
            assert result.q.base.size == ARM.config_size + 2 + 3 * kept  # `out` as made
            history_buffer = result.history.base
            assert (history_buffer is result.q.base) == (rows <= kept)
            assert history_buffer.size == (result.q.base.size if rows <= kept else 3 * rows)
            if result.restarts == 0:  # one attempt: its last step is the answer
                assert result.history[-1, 1] == result.position_error
    assert lengths == {True, False}  # both kinds of history were met


def test_pose_goal_row_and_checks():
    R = Rotation.from_rotvec([0.3, -1.2, 2.0]).as_matrix()
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, (0.3, -0.1, 0.5)
    goal = ik.Pose("flange", T, weight=2.5, point=(0.0, 0.0, 0.1))
    expected = [0.0, 0.0, 0.1, 0.3, -0.1, 0.5, *R.ravel(), 0.0, 0.0, 0.0, 2.5, 0.0, -1.0]
    assert goal._rows.tolist() == [expected]  # the layout of iksolve.kernels.goals
    assert not goal.target.flags.writeable and goal.target is not T
    same_frame = ik.Pose(ARM.frame_index("flange"), T)  # by index: the same kernel row
    assert same_frame.kernel_arrays(ARM)[0] is goal.kernel_arrays(ARM)[0]
    assert goal.kernel_arrays(ARM)[0].tolist() == [[ik.goals.POSE, ARM.frame_index("flange"), -1]]
    with pytest.raises(ik.InputError, match="unknown frame"):
        ik.Pose("flang", T).kernel_arrays(ARM)
    for bad, match in ((np.inf, "NaN or inf"), (np.nan, "NaN or inf"), (1.001, "rotation")):
        broken = T.copy()
        broken[1, 1] = bad
        message = f"^target('s 3x3 block is not a| contains) .*{match}"
        with pytest.raises(ik.InputError, match=message):
            ik.Pose("flange", broken)
    reflection = "target's 3x3 block is not a rotation"
    with pytest.raises(ik.InputError, match=reflection):
        ik.Pose("flange", np.diag([1.0, 1.0, -1.0, 1.0]))
    for k, bad in ((0, 0.3), (2, -1e-5), (3, 0.999)):  # the position in the last row: transposed
        broken = T.copy()
        broken[3, k] = bad
        with pytest.raises(ik.InputError, match=r"target's last row must be \(0, 0, 0, 1\)"):
            ik.Pose("flange", broken)
    nearly = T.copy()
    nearly[3, 1] = 1e-9  # within 1e-6
    assert ik.Pose("flange", nearly)._rows.tolist() == ik.Pose("flange", T)._rows.tolist()
    with pytest.raises(ik.InputError, match="last row"):
        ik.Pose("flange", T.T)
    with pytest.raises(ik.InputError, match="target must have shape"):
        ik.Pose("flange", np.eye(3))
    with pytest.raises(ik.InputError, match="weight"):
        ik.Pose("flange", T, weight=0.0)
    with pytest.raises(ik.InputError, match="point"):
        ik.Pose("flange", T, point=(0.0, np.nan, 0.0))


def test_goals_are_immutable_values():
    target = np.array([0.3, 0.0, 0.5])
    goal = ik.Position("flange", target)
    target[0] = 9.0  # the caller's array is copied, not shared
    assert goal.target[0] == 0.3
    with pytest.raises(AttributeError, match="immutable"):
        goal.target = (0.1, 0.0, 0.5)
    with pytest.raises(ValueError, match="read-only"):
        goal.target[0] = 0.1
    assert ik.solve(ARM, goal).goal_errors.shape == (1, 2)


def test_what_set_ups_are_made_from_cannot_be_replaced():
    model = arm7()
    for name in ("lower", "upper", "stiffness", "rotational", "dof_names", "nodes"):
        with pytest.raises(AttributeError, match=f"Model.{name} is fixed"):
            setattr(model, name, getattr(model, name))
    with pytest.raises(ValueError, match="read-only"):
        model.stiffness[0] = 2.0
    model.name = "renamed"  # a label: free to change
    assert model.name == "renamed"


def test_remembered_options_still_take_effect_and_are_checked():
    goal = ik.Position("flange", ARM.fk(ARM.random_configuration(4))["flange"][:3, 3])
    loose = ik.solve(ARM, goal, tolerance=1e-2, restarts=1)
    tight = ik.solve(ARM, goal, tolerance=1e-8, restarts=1)
    assert loose.iterations < tight.iterations and tight.position_error <= 1e-8
    assert ik.solve(ARM, goal, tolerance=1e-2, restarts=1).iterations == loose.iterations
    with pytest.raises(ik.InputError, match="restarts"):
        ik.solve(ARM, goal, tolerance=1e-2, restarts=True)  # True == 1, but not an integer
    assert ik.solve(ARM, goal, tolerance=1e-2, max_iterations=50).success
    with pytest.raises(ik.InputError, match="max_iterations"):  # equal values, other order
        ik.solve(ARM, goal, max_iterations=50.0, tolerance=1e-2)
    assert ik.solve(ARM, goal, stiffness="joints").success
    assert ik.solve(ARM, goal, stiffness=np.ones(7)).success  # an array after a remembered set
    for i in range(100):  # many different option sets: the memory stays bounded
        ik.solve(ARM, goal, tolerance=1e-3 + 1e-5 * i)
    assert len(memo_of(ARM).solvers) <= 64


def test_target_clamp_shortens_steps_but_still_converges():
    target = ARM.fk(ARM.random_configuration(6))["flange"][:3, 3]
    free = ik.solve(ARM, [ik.Position("flange", target)], method="dls", restarts=0)
    clamped = ik.solve(ARM, [ik.Position("flange", target)], method="dls", restarts=0,
                       target_clamp=0.05, max_iterations=200)
    assert free.success and clamped.success
    assert clamped.iterations > free.iterations
    with pytest.raises(ik.InputError, match="target_clamp"):
        ik.solve(ARM, [ik.Position("flange", target)], target_clamp=0.0)


@pytest.mark.parametrize(("method", "floor"), [("dls", 14), ("lm", 14), ("cg", 14),
                                               ("pinv", 14), ("sdls", 12)])
def test_wasp_six_feet_at_once(method, floor, shared_data):
    wasp = ik.load(shared_data / "skel" / "wasp.skel")
    feet = [n for n in wasp.joint_names if n.startswith("knee")]
    assert len(feet) == 6
    rng = np.random.default_rng(21)
    reached = 0
    for _ in range(15):
        fk = wasp.fk(wasp.random_configuration(rng))
        result = ik.solve(wasp, [ik.Position(f, fk[f][:3, 3]) for f in feet], method=method)
        assert wasp.within_limits(result.q)
        assert result.success == (result.position_error <= 1e-4)
        reached += result.success
    assert reached >= floor


def test_pixel_tolerance_on_a_camera_stops_early_and_keeps_the_screen_error():
    eye = np.eye(4)
    eye[:3, :3] = Rotation.from_euler("x", 180, degrees=True).as_matrix()  # look down -z
    eye[:3, 3] = (0.3, 0.0, 5.0)
    camera = ik.Camera(eye, focal=800.0)
    target = ARM.fk(ARM.random_configuration(4))["flange"][:3, 3]
    fine = ik.solve(ARM, [ik.Position("flange", target)], method="dls", restarts=0)
    coarse = ik.solve(ARM, [ik.Position("flange", target)], method="dls", restarts=0,
                      camera=camera, pixel_tolerance=2.0)
    assert fine.success and coarse.success
    assert coarse.iterations < fine.iterations
    reached = ARM.fk(coarse.q)["flange"][:3, 3]
    assert np.linalg.norm(camera.project(reached) - camera.project(target)) <= 2.0
    goal = ik.Position("flange", target)  # one goal alone: its arrays are shared
    assert ik.solve(ARM, goal, restarts=0, camera=camera, pixel_tolerance=2.0).success
    assert ik.solve(ARM, goal, restarts=0).iterations == fine.iterations  # not loosened
    assert goal.kernel_arrays(ARM)[1][0, 20] == -1.0
    behind = ik.Camera(np.eye(4), focal=800.0)
    with pytest.raises(ik.InputError, match="behind the camera"):
        ik.solve(ARM, [ik.Position("flange", (0.3, 0.0, -0.5))], camera=behind)


def test_fallback_takes_over_when_the_first_method_fails():
    target = _pose_targets(ARM, "flange", 1, seed=14)[0]
    alone = ik.solve(ARM, [ik.Pose("flange", target)], method="transpose", restarts=0,
                     max_iterations=60)
    helped = ik.solve(ARM, [ik.Pose("flange", target)], method="transpose", restarts=0,
                      max_iterations=60, fallback="lm")
    assert not alone.success and helped.success and helped.method == "lm"
    assert helped.iterations > alone.iterations
    with pytest.raises(ik.InputError, match="fallback"):
        ik.solve(ARM, [ik.Pose("flange", target)], fallback="nope")


def test_separate_chains_reach_each_limb(shared_data):
    wasp = ik.load(shared_data / "skel" / "wasp.skel")
    feet = [n for n in wasp.joint_names if n.startswith("knee")]
    start = wasp.rest_pose()
    q_goal = wasp.random_configuration(np.random.default_rng(2))
    q_goal[:3] = start[:3]  # the root stays: each leg alone can reach its foot's target
    fk = wasp.fk(q_goal)
    goals = [ik.Position(f, fk[f][:3, 3]) for f in feet]
    result = ik.solve(wasp, goals, base="root", separate=True, method="lm")
    assert result.success and result.goal_errors.shape == (6, 2)
    np.testing.assert_array_equal(result.q[:3], start[:3])  # the root's own DOFs never move
    with pytest.raises(ik.InputError, match="base"):
        ik.solve(wasp, goals, separate=True)


def test_default_stiffness_is_the_plain_jacobian_for_newton_methods_only():
    goal = ik.Pose("flange", ARM.fk(ARM.random_configuration(21))["flange"])
    for method, default in (("dls", "joints"), ("lm", "joints"), ("sdls", "bone_length")):
        plain = ik.solve(ARM, goal, method=method, restarts=0)
        named = ik.solve(ARM, goal, method=method, restarts=0, stiffness=default)
        other = ik.solve(ARM, goal, method=method, restarts=0,
                         stiffness="bone_length" if default == "joints" else "joints")
        assert np.array_equal(plain.history, named.history)
        assert not np.array_equal(plain.history, other.history)


def test_default_restarts_reach_a_goal_that_twenty_miss():
    rng = np.random.default_rng(40)
    configurations = [ARM.random_configuration(rng) for _ in range(776)]
    goal = ik.Pose("flange", ARM.fk(configurations[775])["flange"])  # found by a scan
    tolerances = {"tolerance": 1e-5, "angle_tolerance": 1e-4}
    twenty = ik.solve(ARM, goal, restarts=20, **tolerances)
    default = ik.solve(ARM, goal, **tolerances)
    assert not twenty.success and twenty.restarts == 20
    assert default.success and 20 < default.restarts <= 100
    assert ik.Options.from_kwargs({}, "dls").restarts == 100
    assert ik.Options.from_kwargs({}, "ccd").restarts == 20  # (slower attempts)


def test_stiffness_makes_a_dof_move_less():
    target = ARM.fk(ARM.random_configuration(10))["flange"][:3, 3]
    start = ARM.rest_pose()
    moves = {}
    for label, stiffness in (("even", np.ones(7)), ("stiff base", [50.0] + [1.0] * 6)):
        result = ik.solve(ARM, [ik.Position("flange", target)], method="dls", restarts=0,
                          stiffness=np.array(stiffness), max_iterations=200)
        assert result.success
        moves[label] = abs(result.q[0] - start[0])
    assert moves["stiff base"] < 0.5 * moves["even"]
    assert ik.solve(ARM, [ik.Position("flange", target)], stiffness="joints").success
    with pytest.raises(ik.InputError, match="stiffness"):
        ik.solve(ARM, [ik.Position("flange", target)], stiffness="soft")
    with pytest.raises(ik.InputError, match="stiffness"):
        ik.solve(ARM, [ik.Position("flange", target)], stiffness=np.ones(3))


def test_bone_length_stiffness_follows_the_levers():
    stiffness = ARM.bone_length_stiffness
    assert stiffness.shape == (7,) and np.all(stiffness > 0)
    assert stiffness[0] > stiffness[-1]  # the base carries the longest lever


def test_custom_joint_models_solve_with_lbfgsb_and_errors_are_true():
    def slide_and_turn(q):
        out = np.eye(4)
        out[:3, :3] = Rotation.from_rotvec([0, 0, q[0]]).as_matrix()
        out[:3, 3] = [0.2 * q[0], 0, 0]
        return out

    builder = ik.ModelBuilder()
    builder.add("screw", ik.Custom(slide_and_turn, 1, lower=-2, upper=2))
    builder.add("elbow", ik.Hinge((0, 0, 1), lower=-2, upper=2), parent="screw",
                offset=(0.5, 0, 0))
    builder.add("tip", parent="elbow", offset=(0.4, 0, 0))
    model = builder.build()
    target = model.fk([0.7, -0.4])["tip"][:3, 3]
    result = ik.solve(model, [ik.Position("tip", target)], method="lbfgsb")
    assert result.success
    assert np.linalg.norm(model.fk(result.q)["tip"][:3, 3] - target) <= 1e-4
    with pytest.raises(ik.InputError, match="custom joints"):
        ik.solve(model, [ik.Position("tip", target)], method="dls")


def test_analytic_pole_sets_the_knee_direction():
    builder = ik.ModelBuilder()
    builder.add("hip", ik.Ball())
    builder.add("knee", ik.Hinge((1, 0, 0), lower=0.0, upper=2.8), parent="hip",
                offset=(0, -0.45, 0))
    builder.add("ankle", parent="knee", offset=(0, -0.45, 0))
    leg = builder.build()
    target = np.array([0.1, -0.7, 0.2])
    for pole in ((0.0, -0.3, 1.0), (1.0, -0.3, 0.0)):
        result = ik.solve(leg, [ik.Position("ankle", target)], method="analytic", pole=pole)
        assert result.success and result.iterations == 1
        fk = leg.fk(result.q)
        assert np.linalg.norm(fk["ankle"][:3, 3] - target) < 1e-9
        knee = fk["knee"][:3, 3]
        axis = target / np.linalg.norm(target)
        off_line = knee - (knee @ axis) * axis
        towards = np.array(pole) - (np.array(pole) @ axis) * axis
        assert off_line @ towards > 0  # the knee bends toward the pole's side
        normal = np.cross(axis, towards)
        assert abs(knee @ normal) < 1e-9  # ... in the plane of hip, pole and target
    with pytest.raises(ik.InputError, match="pole"):
        ik.solve(leg, [ik.Position("ankle", target)], method="analytic", pole=(1, 2))


def test_start_outside_the_limits_is_clamped_with_a_warning():
    start = ARM.rest_pose()
    start[3] = 1.0  # joint4 must stay below -0.0698
    target = ARM.fk(ARM.rest_pose())["flange"][:3, 3]
    with pytest.warns(ik.IKWarning, match=r"q0 is outside the joint limits at coordinate 3"):
        result = ik.solve(ARM, [ik.Position("flange", target)], q0=start)
    assert result.success and ARM.within_limits(result.q)


def test_restarts_start_from_the_stored_configuration_nearest_the_goal():
    configs, world = ARM.restart_seeds(0)
    assert configs.shape == (512, ARM.config_size) and world.shape == (512, len(ARM.nodes), 4, 4)
    assert all(ARM.within_limits(q) for q in configs[:20])
    flange = ARM.frame_index("flange")
    np.testing.assert_allclose(world[7], ARM.fk_array(configs[7]))
    goal = ik.Pose("flange", world[7, flange])
    # one step from the rest pose cannot reach it; the first restart starts at configs[7]
    result = ik.solve(ARM, goal, max_iterations=1, restarts=1)
    assert result.success and result.restarts == 1
    np.testing.assert_array_equal(result.q, configs[7])
    other, _ = ARM.restart_seeds(1)
    assert not np.array_equal(other, configs)  # the seed option draws another table
    # never the configurations users draw with the same seed (goals would be found for free)
    drawn = ARM.random_configuration(np.random.default_rng(0))
    assert np.abs(configs - drawn).max(axis=1).min() > 1e-3


def test_the_short_path_and_the_general_path_give_the_same_answer():
    goal = ik.Pose("flange", ARM.fk(ARM.random_configuration(12))["flange"])
    short = ik.solve(ARM, goal, tolerance=1e-5)
    general = ik.solve(ARM, goal, tolerance=1e-5, active=np.ones(ARM.dof_count, dtype=bool))
    np.testing.assert_array_equal(short.q, general.q)
    assert (short.iterations, short.status, short.success) == (
        general.iterations, general.status, general.success)
    np.testing.assert_array_equal(short.history, general.history)


def test_compiled_results_own_their_arrays():
    goal = ik.Pose("flange", _pose_targets(ARM, "flange", 1, seed=5)[0])
    first, second = ik.solve(ARM, goal), ik.solve(ARM, goal)
    assert first.success and second.success
    # a row per attempt start and per step
    assert first.history.shape == (first.iterations + first.restarts + 1, 3)
    np.testing.assert_array_equal(first.goal_errors, [[first.position_error,
                                                       first.angle_error]])
    first.q[:] = 0.0  # each result's arrays are its own
    first.history[:] = -1.0
    assert np.all(second.q != 0.0) and np.all(second.history >= 0.0)
    first.history = np.zeros((0, 3))  # the attributes stay assignable
    first.goal_errors = np.ones((1, 2))
    assert first.history.shape == (0, 3) and first.goal_errors[0, 0] == 1.0


def _plateaued(history, steps):
    """True when the last `steps` costs of one attempt's history stayed above 90% of the
    best cost before them (the plateau rule, read from the outside)."""
    cost = history[:, 0]
    return bool(np.all(cost[-steps:] >= 0.9 * cost[:-steps].min()))


def test_an_attempt_that_stops_closing_in_ends_early():
    out_of_reach = [ik.Position("flange", (3.0, 0.0, 0.5))]  # cost falls, then levels off
    ended = ik.solve(ARM, out_of_reach, restarts=0, max_iterations=200)
    kept_on = ik.solve(ARM, out_of_reach, restarts=0, max_iterations=200, plateau_steps=0,
                       stall_iterations=200, min_progress=1e-300)
    assert ended.status == "local_minimum" and not ended.success
    assert kept_on.iterations == 200 and ended.iterations < 30
    assert _plateaued(ended.history, 2) or _plateaued(ended.history, 5)
    assert not _plateaued(ended.history[:-1], 5)  # and not one step sooner
    # the price: the best answer to an unreachable goal may end a little further off (here,
    # with the plain Jacobian, it ends 1% closer: dls kept on drifts away again)
    assert ended.position_error < 1.02 * kept_on.position_error
    for bad in (-1, 2.5, True):
        with pytest.raises(ik.InputError, match="plateau_steps"):
            ik.solve(ARM, out_of_reach, plateau_steps=bad)


def test_restart_order_distances_match_the_stored_frames():
    from iksolve.goals import encode_goals
    from iksolve.kernels.attempts import seed_distances as _seed_distances

    configs, world = ARM.restart_seeds(0)
    flange = ARM.frame_index("flange")
    target = ARM.fk(ARM.random_configuration(9))["flange"]
    goals = [ik.Pose("flange", target, weight=2.0), ik.Position("link3", (0.1, 0.2, 0.3))]
    turn = 0.25
    got = _seed_distances(ARM.restart_table(0)[1], *encode_goals(ARM, goals), turn)
    link3 = ARM.frame_index("link3")
    expected = 4.0 * (np.sum((world[:, flange, :3, 3] - target[:3, 3]) ** 2, axis=1)
                      + turn * 0.5 * np.sum((world[:, flange, :3, :3] - target[:3, :3]) ** 2,
                                            axis=(1, 2)))
    expected += np.sum((world[:, link3, :3, 3] - (0.1, 0.2, 0.3)) ** 2, axis=1)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-14)


def test_singular_and_limit_pushed_inverse_solves_never_raise_from_the_kernel():
    # a frozen DOF leaves a zero column, so the square system's J is 6 x 7; joints pushed
    # against their limits zero more columns (singular): thousands in one process, which a
    # kernel raising through its unmanaged views used to end with a corrupted heap
    code = """
import numpy as np
import iksolve as ik
from iksolve.figures import arm7
m = arm7()
singular = 0
for s in range(2500):
    q = m.random_configuration(seed=s)
    goal = ik.Pose("flange", m.fk(q)["flange"])
    q0 = np.clip(q + 3.0 * np.sign(np.sin(s + np.arange(7))), m.lower, m.upper)  # at limits
    r = ik.solve(m, goal, q0=q0, method="inverse", frozen=["link2"], restarts=1,
                 max_iterations=10)
    assert m.within_limits(r.q) and np.isfinite(r.q).all()
    singular += r.singular
print(singular)
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, result.stderr
    assert int(result.stdout) > 0  # the singular case was met, and answered
    target = ARM.fk(ARM.random_configuration(seed=100))["flange"]  # the report's case
    answer = ik.solve(ARM, [ik.Pose("flange", target)], method="inverse", frozen=["link2"])
    assert answer.success and answer.singular  # the inverse on the six free columns


@pytest.mark.parametrize("method", ["dls", "lm", "ccd", "fabrik"])
def test_max_total_iterations_caps_the_whole_call(method):
    far = [ik.Position("flange", (3.0, 0.0, 0.5))]  # out of reach: every restart would run
    capped = ik.solve(ARM, far, method=method, max_iterations=5, max_total_iterations=12)
    assert capped.iterations == 12 and not capped.success  # restarts ran until the cap
    assert len(capped.history) == capped.iterations + capped.restarts + 1
    uncapped = ik.solve(ARM, far, method=method, max_iterations=5, restarts=10)
    assert uncapped.iterations > 12  # the cap, not the stopping rules, ended the first
    with pytest.raises(ik.InputError, match="max_total_iterations"):
        ik.solve(ARM, far, max_total_iterations=0)


def test_time_limit_bounds_separate_chains_together(shared_data):
    wasp = ik.load(shared_data / "skel" / "wasp.skel")
    far = [ik.Position(f, (50.0, 50.0, 50.0)) for f in wasp.joint_names
           if f.startswith("knee")][:4]  # out of reach: each chain alone would use its limit
    ik.solve(wasp, far, base="root", separate=True, restarts=0, max_iterations=1)  # load code
    start = time.perf_counter()
    result = ik.solve(wasp, far, base="root", separate=True, time_limit=0.02,
                      restarts=10**6, max_iterations=50)
    took = time.perf_counter() - start
    assert result.status == "time_limit" and not result.success
    assert took < 0.06 and result.time <= took  # one limit for all chains, not one each


def test_frozen_takes_one_name_and_the_errors_name_what_they_mean():
    goal = ik.Pose("flange", ARM.fk(ARM.random_configuration(3))["flange"])
    one = ik.solve(ARM, goal, frozen="link1")
    listed = ik.solve(ARM, goal, frozen=["link1"])
    assert np.array_equal(one.q, listed.q) and one.q[0] == ARM.rest_pose()[0]
    with pytest.raises(ik.InputError, match="pixel_tolerance needs camera"):
        ik.solve(ARM, goal, pixel_tolerance=2.0)
    with pytest.raises(ik.InputError, match="not an ancestor of the tip 'link2'"):
        ik.solve(ARM, ik.Position("link2", (0.1, 0.0, 0.3)), base="link5")


def test_separate_chains_that_share_joints_are_warned_of():
    legs = two_legs(ik.Fixed())
    goals = [ik.Position("knee_l", (-0.2, -0.4, 0.1)), ik.Position("foot_l", (-0.2, -0.8, 0.2))]
    with pytest.warns(ik.IKWarning, match="share the joints hip_l"):
        ik.solve(legs, goals, base="root", separate=True)
    apart = [ik.Position("foot_l", (-0.2, -0.8, 0.2)), ik.Position("foot_r", (0.2, -0.8, 0.2))]
    ik.solve(legs, apart, base="root", separate=True)  # disjoint legs: no warning (an error)


def test_an_attempt_still_closing_in_is_not_cut_at_its_iteration_count():
    # a one-degree step clamp needs more steps than the default 30 for a goal 0.92 rad from
    # rest: the first attempt goes on while its cost keeps falling, and the answer stays
    # near rest (cut at 30, a restart from a stored random configuration ended 3-5 rad away)
    rest = ARM.rest_pose()
    rng = np.random.default_rng(2)
    for _ in range(5):
        turn = rng.normal(size=ARM.dof_count)
        q_goal = ARM.clamp(rest + 0.92 * turn / np.linalg.norm(turn))
        goal = [ik.Pose("flange", ARM.fk(q_goal)["flange"])]
        result = ik.solve(ARM, goal, max_step=np.radians(1.0), target_clamp=0.01)
        assert result.success and result.restarts == 0 and result.iterations > 30
        assert np.linalg.norm(result.q - rest) < 1.0
        # a max_iterations the caller gives is a hard cap on each attempt
        capped = ik.solve(ARM, goal, max_step=np.radians(1.0), target_clamp=0.01,
                          max_iterations=30, restarts=0)
        assert capped.iterations == 30 and capped.status == "max_iterations"
    with pytest.raises(ik.InputError, match=r"max_attempt_iterations \(10\) must be >= "
                                            r"max_iterations \(20\)"):
        ik.solve(ARM, goal, max_iterations=20, max_attempt_iterations=10)


@pytest.mark.parametrize(("model", "effector"), [(ARM, "flange"), (arm6(), "tool")])
def test_transpose_reaches_pose_goals_with_its_defaults(model, effector):
    # measured on 200 goals each: 99.5% (0% with the optimal alpha alone, 50 steps)
    targets = _pose_targets(model, effector, 40, seed=21)
    results = [ik.solve(model, [ik.Pose(effector, t)], method="transpose") for t in targets]
    for result in results:
        assert result.success == _within(result)
    assert np.mean([r.success for r in results]) >= 0.9
