"""The Python solver families: CCD, FABRIK, the analytic two-bone limb and L-BFGS-B."""

import itertools
import subprocess
import sys
import time

import numpy as np
import pytest

import iksolve as ik
from ccd_reference import reference_pattern_move, reference_sweep
from iksolve.figures import arm7, humanoid
from iksolve.goals import encode_goals
from iksolve.kernels import ccd as kernel_ccd
from iksolve.solvers import STATUSES
from iksolve.solvers.analytic import _SWIVELS, _closest_solution, solve_analytic
from iksolve.solvers.attempts import Driver, State, evaluate, stepwise
from iksolve.solvers.ccd import _Sweep, solve_ccd
from iksolve.solvers.fabrik import _point_tree, solve_fabrik
from iksolve.solvers.jacobian import goal_errors
from iksolve.solvers.options import Options, kernel_parameters
from iksolve.solvers.quasi_newton import solve_lbfgsb
from iksolve.solvers.solver import _scale
from small_figures import two_legs

ARM = arm7()
HUMANOID = humanoid()
SOLVERS = {"ccd": solve_ccd, "fabrik": solve_fabrik, "analytic": solve_analytic,
           "lbfgsb": solve_lbfgsb}


def planar_arm():
    builder = ik.ModelBuilder("planar")
    builder.add("a", ik.Hinge((0, 0, 1), lower=-2.5, upper=2.5))
    builder.add("b", ik.Hinge((0, 0, 1), lower=-2.5, upper=2.5), parent="a", offset=(1, 0, 0))
    builder.add("c", ik.Hinge((0, 0, 1), lower=-2.5, upper=2.5), parent="b", offset=(0.8, 0, 0))
    builder.add("tip", parent="c", offset=(0.6, 0, 0))
    return builder.build()


def ball_chain():
    builder = ik.ModelBuilder("chain")
    builder.add("base")
    builder.add("shoulder", ik.Ball(lower=-2, upper=2), parent="base", offset=(0, 0, 0.2))
    builder.add("elbow", ik.Ball("zxy", lower=-2, upper=2, intrinsic=True), parent="shoulder",
                offset=(0, 0, 0.5))
    builder.add("wrist", ik.Spherical(), parent="elbow", offset=(0, 0, 0.4))
    builder.add("tip", parent="wrist", offset=(0, 0.05, 0.2))
    return builder.build()


def two_arm_tree():
    builder = ik.ModelBuilder("tree")
    builder.add("root", ik.Hinge((0, 0, 1), lower=-3, upper=3))
    builder.add("spine", ik.Ball(lower=-1, upper=1), parent="root", offset=(0, 0, 0.5))
    for side, x in (("l", -0.3), ("r", 0.3)):
        builder.add(f"shoulder_{side}", ik.Ball(lower=-2, upper=2), parent="spine",
                    offset=(x, 0, 0.4))
        lower, upper = (-2.5, 0.0) if side == "l" else (0.0, 2.5)
        builder.add(f"elbow_{side}", ik.Hinge((0, 1, 0), lower=lower, upper=upper),
                    parent=f"shoulder_{side}", offset=(x, 0, 0))
        builder.add(f"hand_{side}", parent=f"elbow_{side}", offset=(x, 0, 0))
    return builder.build()


def legs_on_a_quaternion_root():
    return two_legs(ik.Spherical())


def legs_on_a_free_root():
    return two_legs(ik.Free(lower=-1, upper=1), "free legs")


def slide_and_mimic_chain():
    builder = ik.ModelBuilder("slide")
    builder.add("slide", ik.Prismatic((1, 0, 0), lower=-1, upper=1))
    builder.add("a", ik.Hinge((0, 0, 1), lower=-2, upper=2), parent="slide")
    builder.add("b", ik.Mimic("a", (0, 0, 1), multiplier=0.5), parent="a", offset=(1, 0, 0))
    builder.add("c", ik.Hinge((0, 0, 1), lower=-2, upper=2), parent="b", offset=(0.7, 0, 0))
    builder.add("tip", parent="c", offset=(0.5, 0, 0))
    return builder.build()


def leg(hip=None, knee_limits=(0.0, 2.5), ankle=(0.0, -0.42, 0.03), knee=None):
    builder = ik.ModelBuilder("leg")
    builder.add("pelvis")
    builder.add("hip", hip or ik.Ball(), parent="pelvis", offset=(0.1, 0, 0))
    builder.add("knee", knee or ik.Hinge((1, 0, 0), lower=knee_limits[0], upper=knee_limits[1]),
                parent="hip", offset=(0, -0.45, 0))
    builder.add("ankle", parent="knee", offset=ankle)
    return builder.build()


def reachable(model, effectors, count, seed, pose=False):
    """Goal lists made by FK of random in-limit configurations."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        fk = model.fk(model.random_configuration(rng))
        out.append([ik.Pose(e, fk[e]) if pose else ik.Position(e, fk[e][:3, 3])
                    for e in effectors])
    return out


def run(method, model, goals, q0=None, scale=None, **options):
    goal_int, goal_flt = encode_goals(model, goals)
    start = model.rest_pose() if q0 is None else q0
    scale = np.ones(model.dof_count) if scale is None else scale
    return SOLVERS[method](model, goal_int, goal_flt, start,
                           Options.from_kwargs(options, method), scale)


def measured_errors(model, goals, q):
    """(ng, 2) goal errors at q: the compiled check, or plain FK for Position goals."""
    if not model.has_custom:
        return goal_errors(model, q, *encode_goals(model, goals))
    fk = model.fk(q)
    assert all(isinstance(g, ik.Position) for g in goals)
    return np.array([[np.linalg.norm(fk[g.effector][:3, :3] @ g.point + fk[g.effector][:3, 3]
                                     - g.target), -1.0] for g in goals])


def check_honest(model, goals, result, method, tol=1e-4, angle_tol=1e-3):
    """The contract every family keeps, whatever the outcome."""
    assert result.method == method
    assert np.isfinite(result.q).all() and model.within_limits(result.q)
    for qi in model._quat_q:
        assert abs(np.linalg.norm(result.q[qi:qi + 4]) - 1.0) < 1e-12
    errors = measured_errors(model, goals, result.q)
    np.testing.assert_allclose(result.goal_errors, errors, atol=1e-12)
    within = bool(np.all(errors[:, 0] <= tol) and np.all(errors[:, 1] <= angle_tol))
    assert result.success == within
    assert result.status in STATUSES
    assert (result.status == "converged") == result.success
    assert result.history.ndim == 2 and result.history.shape[1] == 3
    assert result.history.shape[0] >= result.iterations >= 0
    assert result.time >= 0.0


def success_rate(method, model, goal_lists, **options):
    """Fraction of goal lists reached, checking the contract on every answer."""
    reached = 0
    for goals in goal_lists:
        result = run(method, model, goals, **options)
        check_honest(model, goals, result, method, options.get("tolerance", 1e-4),
                     options.get("angle_tolerance", 1e-3))
        reached += result.success
    return reached / len(goal_lists)


# ----------------------------------------------------------------- success-rate floors
# Measured (seed 7, max_iterations=200, restarts=5), in order, with the restarts drawn from
# `restart_stream` (from default_rng(seed) before, when fabrik on the tree made 0.95):
# 0.97, 0.95, 0.9, 1.0, 1.0, then fabrik 1.0 on all five, and on the tree with goal seeds 8,
# 9, 10 (before issue 18 item 9: 0.97, 1.0, 0.8, 1.0, 1.0; on the tree 0.9, 0.95, 0.95).
@pytest.mark.parametrize(("method", "model", "effectors", "count", "floor"), [
    ("ccd", planar_arm(), ["tip"], 30, 0.9),
    ("ccd", ARM, ["flange"], 20, 0.9),
    ("ccd", two_arm_tree(), ["hand_l", "hand_r"], 10, 0.8),
    ("ccd", legs_on_a_free_root(), ["foot_l", "foot_r"], 10, 0.9),
    ("ccd", slide_and_mimic_chain(), ["tip"], 10, 0.9),
    ("fabrik", planar_arm(), ["tip"], 30, 0.95),
    ("fabrik", ball_chain(), ["tip"], 30, 0.95),
    ("fabrik", two_arm_tree(), ["hand_l", "hand_r"], 20, 0.9),
    ("fabrik", legs_on_a_quaternion_root(), ["foot_l", "foot_r"], 10, 0.9),
    ("fabrik", legs_on_a_free_root(), ["foot_l", "foot_r"], 10, 0.9),
])
def test_position_goals_are_reached(method, model, effectors, count, floor):
    goal_lists = reachable(model, effectors, count, seed=7)
    rate = success_rate(method, model, goal_lists, max_iterations=200, restarts=5)
    assert rate >= floor


def test_ccd_reaches_pose_goals_with_its_defaults():
    # measured on 200 arm7 pose goals: 97% (0% before turns were weighed by the tolerances
    # and sweeps extrapolated by the pattern move)
    assert success_rate("ccd", ARM, reachable(ARM, ["flange"], 40, seed=23, pose=True)) >= 0.8


def test_a_first_lbfgsb_call_in_a_process_holds_its_time_limit():
    # loading SciPy and the compiled code (0.3-1 s) falls before the clock: the solve works
    # within its limit from the first call (it used to spend the limit loading)
    code = """
import time
import iksolve as ik
from iksolve.figures import arm7
m = arm7()
goal = [ik.Pose("flange", m.fk(m.random_configuration(seed=1))["flange"])]
first = ik.solve(m, goal, method="lbfgsb", time_limit=0.02, tolerance=1e-12)
solver = ik.Solver(m, "lbfgsb", time_limit=0.02, tolerance=1e-12)
start = time.perf_counter()
second = solver.solve(goal)
print(first.time, first.iterations, time.perf_counter() - start, second.iterations)
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    took, steps, solver_took, solver_steps = (float(x) for x in result.stdout.split())
    # the limit held (within a step, and some slack for a busy machine) and was used to solve
    # (the loading spent it all: 33 ms, no step)
    assert took < 0.02 + 0.03 and steps > 0
    assert solver_took < 0.02 + 0.03 and solver_steps > 0


def one_sweep(sweep, state, deadline=np.inf):
    """The compiled sweep alone, from `state` (left as it is), as a new State."""
    arrays = [a.copy() for a in (state.q, state.world, state.col_axis, state.col_point,
                                 state.residual, state.errors)]
    cost = kernel_ccd.ccd_sweep(tuple(arrays), sweep.problem, deadline - time.perf_counter())
    return State(*arrays, cost, state.goal_flt)


CCD_FIGURES = [
    (planar_arm(), ["tip"], False),
    (ARM, ["flange"], True),
    (two_arm_tree(), ["hand_l", "hand_r"], False),
    (legs_on_a_free_root(), ["foot_l", "foot_r"], False),
    (slide_and_mimic_chain(), ["tip"], False),
    (ball_chain(), ["tip"], True),
]


def ccd_problems(model, effectors, pose):
    """Encoded goals and sweeps, every other one with some DOFs frozen, and random starts."""
    rng = np.random.default_rng(5)
    for index, goals in enumerate(reachable(model, effectors, 6, seed=9, pose=pose)):
        goal_int, goal_flt = encode_goals(model, goals)
        scale = _scale(model, None, (), None, [])
        if index % 2:  # some DOFs frozen (quaternion joints partly)
            scale[rng.random(model.dof_count) < 0.3] = 0.0
        yield (goal_int, goal_flt, scale, _Sweep(model, goal_int, goal_flt, scale),
               model.random_configuration(rng))


@pytest.mark.parametrize(("model", "effectors", "pose"), CCD_FIGURES)
def test_the_compiled_ccd_sweep_moves_as_the_python_one(model, effectors, pose):
    for goal_int, goal_flt, scale, sweep, q in ccd_problems(model, effectors, pose):
        state = evaluate(model, q, goal_int, goal_flt)
        for _ in range(3):  # from a random start, then from where each sweep left off
            expected = reference_sweep(model, goal_int, goal_flt, scale, state)
            state = one_sweep(sweep, state)
            np.testing.assert_allclose(state.q, expected.q, rtol=0, atol=1e-9)
            np.testing.assert_allclose(state.cost, expected.cost, rtol=1e-9, atol=1e-15)
            np.testing.assert_allclose(state.world, expected.world, rtol=0, atol=1e-9)
            np.testing.assert_allclose(state.residual, expected.residual, rtol=0, atol=1e-9)


def _attempt_under_a_driver(attempt, model, options, state):
    """One attempt from `state` under a new driver: answer, status, steps, kept q, history."""
    driver = Driver(*kernel_parameters(model, options, "ccd"))
    driver.started(state.cost, state.within(options))
    answer, kept, rows = attempt(state, driver)
    return answer, driver.outcome()[0], driver.state.total, kept, np.array(rows)


@pytest.mark.parametrize(("model", "effectors", "pose"), CCD_FIGURES)
def test_a_compiled_ccd_attempt_follows_the_driver_as_a_python_loop_does(model, effectors,
                                                                          pose):
    rules = [Options.from_kwargs(rule, "ccd") for rule in (
        {"tolerance": 1e-4, "angle_tolerance": 1e-3, "max_iterations": 60, "restarts": 0},
        {"max_iterations": 2, "restarts": 0},  # too few
        {"max_iterations": 60, "min_progress": 0.5, "stall_iterations": 2, "restarts": 0})]
    statuses = set()
    for goal_int, goal_flt, _, sweep, q in ccd_problems(model, effectors, pose):
        start = evaluate(model, q, goal_int, goal_flt)
        for options in rules:
            python = stepwise(lambda state, deadline, sweep=sweep, goals=(goal_int, goal_flt):
                              reference_pattern_move(model, *goals, state.q,
                                                     one_sweep(sweep, state)), options)
            expected = _attempt_under_a_driver(python, model, options, start)
            got = _attempt_under_a_driver(sweep.attempt, model, options, start)
            statuses.add(got[1])
            assert got[:3] == expected[:3]
            assert (got[3] is None) == (expected[3] is None)
            if got[3] is not None:
                np.testing.assert_allclose(got[3].q, expected[3].q, rtol=0, atol=1e-12)
                assert got[3].cost == pytest.approx(expected[3].cost, rel=1e-12, abs=1e-18)
            np.testing.assert_allclose(got[4], expected[4], rtol=1e-12, atol=1e-15)
    assert {"max_iterations", "local_minimum"} <= statuses


@pytest.mark.parametrize("method", ["ccd", "fabrik", "lbfgsb"])
def test_restarts_start_as_the_compiled_loop_s_do(method, monkeypatch):
    import iksolve.kernels.attempts as kernel_attempts

    starts = []
    original = kernel_attempts.restart_start

    def recording(*args):
        gap = original(*args)
        starts.append(args[2].copy())  # the start it wrote
        return gap

    monkeypatch.setattr(kernel_attempts, "restart_start", recording)
    goals = [ik.Position("flange", (3.0, 0.0, 0.5))]  # out of reach: every restart is used
    run(method, ARM, goals, restarts=4, max_iterations=3, seed=0)
    assert len(starts) == 4
    # the stored configurations nearest the goal first (an independent numpy ranking)
    configs, world = ARM.restart_seeds(0)
    gaps = np.sum((world[:, ARM.frame_index("flange"), :3, 3] - (3.0, 0.0, 0.5)) ** 2, axis=1)
    for start, index in zip(starts, np.argsort(gaps)[:4], strict=True):
        np.testing.assert_allclose(start, ARM.clamp(configs[index]), atol=1e-12)
    users = np.random.default_rng(0)  # how a user (or a benchmark) draws goals with seed 0
    drawn = [ARM.random_configuration(users) for _ in range(40)]
    assert not any(np.allclose(start, q) for start in starts for q in drawn)


def test_ccd_stops_at_its_deadline():
    goals = reachable(ARM, ["flange"], 1, seed=2, pose=True)[0]
    goal_int, goal_flt = encode_goals(ARM, goals)
    sweep = _Sweep(ARM, goal_int, goal_flt, _scale(ARM, None, (), None, []))
    start = evaluate(ARM, ARM.rest_pose(), goal_int, goal_flt)
    assert np.array_equal(one_sweep(sweep, start, deadline=0.0).q, start.q)  # long past
    assert not np.array_equal(one_sweep(sweep, start).q, start.q)
    far = [ik.Position("flange", (9.0, 0.0, 0.0))]  # unreachable, and it never stalls:
    begin = time.perf_counter()
    result = run("ccd", ARM, far, max_iterations=10**6, stall_iterations=10**6, time_limit=0.05,
                 restarts=0)
    assert result.status == "time_limit" and time.perf_counter() - begin < 0.2
    assert 0 < result.iterations < 10**6


def test_ccd_pose_goals_on_a_chain_with_a_quaternion_wrist():
    model = ball_chain()
    goal_lists = reachable(model, ["tip"], 10, seed=3, pose=True)
    assert success_rate("ccd", model, goal_lists, max_iterations=300) >= 0.9


# ----------------------------------------------------------------- fabrik at default options
def chain_goals(model, effectors, count, seed, base=None):
    """Position goal lists at FK of random in-limit q; with `base`, only the chains' DOFs drawn
    (the rest stay at the rest pose, so every goal is reachable by the chains alone)."""
    assert model.config_size == model.dof_count  # scalar DOFs: the chain mask indexes q too
    chains = None if base is None else np.any(
        [model.active_dofs(tip=e, base=base) for e in effectors], axis=0)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        q = model.random_configuration(rng)
        if chains is not None:
            q = np.where(chains, q, model.rest_pose())
        fk = model.fk(q)
        out.append([ik.Position(e, fk[e][:3, 3]) for e in effectors])
    return out


def fabrik_rate(model, goal_lists, **options):
    """Fraction reached by the public solve (default options unless given), each answer honest."""
    reached = 0
    for goals in goal_lists:
        result = ik.solve(model, goals, method="fabrik", **options)
        check_honest(model, goals, result, "fabrik")
        reached += result.success
    return reached / len(goal_lists)


# Measured at these seeds, new (old: the FABRIK before issue 18 item 9): arm7 40/40 (19/40),
# one attempt 20/20 (0/20, stuck 0.09-0.5 m off), humanoid hands and feet 100/100 (93/100),
# planar arm without restarts 40/40 (38/40), wasp 10/10 (8/10); median 13 ms a solve on
# arm7 (640 ms), 18 ms on the humanoid (104 ms), 170 ms on the wasp (1.3 s), loaded machine.
def test_fabrik_reaches_arm7_point_goals():
    assert fabrik_rate(ARM, chain_goals(ARM, ["flange"], 40, seed=18)) >= 0.95


def test_fabrik_reaches_arm7_point_goals_in_one_attempt_mostly():
    # the fix is in the iteration, not the restarts: one attempt from the rest pose
    assert fabrik_rate(ARM, chain_goals(ARM, ["flange"], 20, seed=19), restarts=0) >= 0.9


def test_fabrik_reaches_humanoid_hands_and_feet():
    human = humanoid()
    goal_lists = [(goals, base) for effector, base, seed in (
        ("hand_l", "chest", 1), ("hand_r", None, 2), ("ankle_l", "pelvis", 3),
        ("toe_r", "pelvis", 4)) for goals in chain_goals(human, [effector], 25, seed, base)]
    reached = 0
    for goals, base in goal_lists:
        result = ik.solve(human, goals, method="fabrik", base=base)
        check_honest(human, goals, result, "fabrik")
        reached += result.success
    assert reached >= 99


def test_fabrik_reaches_a_limited_planar_arm_without_restarts():
    model = planar_arm()
    assert fabrik_rate(model, chain_goals(model, ["tip"], 40, seed=20), restarts=0) >= 0.95


def test_fabrik_reaches_the_wasp_s_six_feet_at_once(shared_data):
    wasp = ik.load(shared_data / "skel" / "wasp.skel")
    feet = [n for n in wasp.joint_names if n.startswith("knee")]
    assert fabrik_rate(wasp, chain_goals(wasp, feet, 10, seed=21)) >= 0.9


def test_fabrik_groups_the_arm7_joints_that_share_a_pivot_or_twist_about_their_bone():
    goal_int, goal_flt = encode_goals(ARM, [ik.Position("flange", (0.4, 0.1, 0.5))])
    tree = _point_tree(ARM, goal_int, goal_flt, ARM.rest_pose(), np.ones(ARM.dof_count))
    assert [ARM.joint_names[j] for j in tree.pivots] == ["link1", "link3", "link4", "link5"]
    # joints 1-2 share the shoulder, 5-6 the wrist; 7 turns the flange about itself only
    assert [sorted(u.coord for u in units) for units in tree.units] == [[0, 1], [2], [3], [4, 5]]
    assert list(tree.parent) == [-1, 0, 1, 2, 3]


def test_lbfgsb_pose_goals_on_the_7dof_arm():
    goal_lists = reachable(ARM, ["flange"], 25, seed=11, pose=True)
    assert success_rate("lbfgsb", ARM, goal_lists, max_iterations=300) >= 0.95


def test_lbfgsb_on_a_quaternion_tree_with_an_orientation_goal():
    model = legs_on_a_quaternion_root()
    rng = np.random.default_rng(4)
    reached = 0
    for _ in range(10):
        fk = model.fk(model.random_configuration(rng))
        goals = [ik.Position("foot_l", fk["foot_l"][:3, 3]),
                 ik.Position("foot_r", fk["foot_r"][:3, 3]), ik.Orientation("root", fk["root"])]
        result = run("lbfgsb", model, goals, q0=model.random_configuration(rng))
        check_honest(model, goals, result, "lbfgsb")
        reached += result.success
    assert reached >= 9


def test_lbfgsb_solves_models_with_custom_joints():
    def slide_and_turn(q):
        out = np.eye(4)
        c, s = np.cos(q[0]), np.sin(q[0])
        out[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
        out[0, 3] = 0.2 * q[1]
        return out

    builder = ik.ModelBuilder()
    builder.add("a", ik.Custom(slide_and_turn, 2, lower=[-2, -1], upper=[2, 1]))
    builder.add("b", ik.Hinge((0, 0, 1), lower=-2, upper=2), parent="a", offset=(1, 0, 0))
    builder.add("tip", parent="b", offset=(0.7, 0, 0))
    model = builder.build()
    target = model.fk([0.4, 0.5, -0.6])["tip"][:3, 3]
    goals = [ik.Position("tip", target)]
    result = run("lbfgsb", model, goals)
    check_honest(model, goals, result, "lbfgsb")
    assert result.success
    with pytest.raises(ik.InputError, match="lbfgsb"):
        run("ccd", model, goals)


# ----------------------------------------------------------------- analytic two-bone
@pytest.mark.parametrize("hip", [ik.Ball(), ik.Ball("zxy", intrinsic=True), ik.Spherical()])
def test_analytic_two_bone_is_exact_where_reachable(hip):
    model = leg(hip)
    rng = np.random.default_rng(5)
    for goals in reachable(model, ["ankle"], 40, seed=2):
        result = run("analytic", model, goals, q0=model.random_configuration(rng))
        check_honest(model, goals, result, "analytic")
        assert result.success and result.iterations == 1
        assert result.position_error <= 1e-9


def test_analytic_swivels_the_limb_where_the_current_plane_breaks_the_hip_limits():
    model = leg(ik.Ball(lower=-1.2, upper=1.2))
    rng = np.random.default_rng(8)
    swivelled = 0
    for goals in reachable(model, ["ankle"], 60, seed=4):
        result = run("analytic", model, goals, q0=model.random_configuration(rng))
        check_honest(model, goals, result, "analytic")
        assert result.success and result.position_error <= 1e-9
        assert len(result.history) == result.iterations + 1
        swivelled += result.iterations > 1
    assert swivelled >= 5  # the search was needed, and found in-limit answers


def test_analytic_keeps_the_knee_in_the_plane_of_hip_current_knee_and_target():
    model = leg(ankle=(0.0, -0.42, 0.0))
    q0 = np.array([0.3, -0.2, 0.1, 0.8])
    target = np.array([0.3, -0.6, 0.3])
    result = run("analytic", model, [ik.Position("ankle", target)], q0=q0)
    assert result.success
    hip = model.fk(q0)["hip"][:3, 3]
    before, after = model.fk(q0)["knee"][:3, 3], model.fk(result.q)["knee"][:3, 3]
    normal = np.cross(before - hip, target - hip)
    assert abs(normal @ (after - hip)) <= 1e-9 * np.linalg.norm(normal)
    assert (after - hip) @ (before - hip) > 0


def test_analytic_unreachable_target_gets_a_straight_limb_toward_it():
    model = leg(ankle=(0.0, -0.42, 0.0), knee_limits=(0.0, 2.5))
    target = np.array([1.5, -1.0, 0.5])
    goals = [ik.Position("ankle", target)]
    result = run("analytic", model, goals, q0=np.array([0.2, 0.1, 0.0, 0.9]))
    check_honest(model, goals, result, "analytic")
    assert not result.success and result.status == "local_minimum"
    assert result.iterations == 1  # no swivel brings it closer: the search stops at once
    fk = model.fk(result.q)
    hip, knee, ankle = (fk[n][:3, 3] for n in ("hip", "knee", "ankle"))
    assert abs(result.q[3]) <= 1e-9
    direction = (target - hip) / np.linalg.norm(target - hip)
    assert np.linalg.norm(np.cross(ankle - hip, direction)) <= 1e-9
    assert np.linalg.norm(np.cross(knee - hip, direction)) <= 1e-9
    assert result.position_error == pytest.approx(np.linalg.norm(target - hip) - 0.87)


# A .skel knee: a Ball with two axes locked by equal limits (at 0 or at other constants,
# which tilt the free axis when they come before it in the product).
LOCKED_KNEES = [
    ik.Ball("xyz", lower=(0.0, 0.0, 0.0), upper=(2.5, 0.0, 0.0)),
    ik.Ball("xyz", lower=(0.0, 0.3, -0.4), upper=(2.5, 0.3, -0.4)),
    ik.Ball("xyz", lower=(0.5, -0.3, -1.0), upper=(0.5, -0.3, 1.5)),
    ik.Ball("zxy", lower=(0.4, -2.0, 0.7), upper=(0.4, 0.5, 0.7), intrinsic=True),
]


@pytest.mark.parametrize("knee", LOCKED_KNEES)
def test_analytic_turns_a_ball_with_two_locked_axes_as_a_hinge(knee):
    model = leg(knee=knee)
    rng = np.random.default_rng(6)
    for goals in reachable(model, ["ankle"], 40, seed=3):
        result = run("analytic", model, goals, q0=model.random_configuration(rng))
        check_honest(model, goals, result, "analytic")
        assert result.success and result.iterations == 1
        assert result.position_error <= 1e-9
        locked = np.flatnonzero(model.lower == model.upper)
        np.testing.assert_array_equal(result.q[locked], model.lower[locked])


def humanoid_goals(effector, base, count, seed, start):
    """Goals by FK of random in-limit configurations of the built-in humanoid, each with a q0
    that differs only on the limb base -> effector (its rest pose, or random)."""
    chain = HUMANOID.active_dofs(tip=effector, base=base)
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q_goal = HUMANOID.random_configuration(rng)
        q0 = q_goal.copy()
        q0[chain] = (HUMANOID.rest_pose() if start == "rest"
                     else HUMANOID.random_configuration(rng))[chain]
        yield [ik.Position(effector, HUMANOID.fk(q_goal)[effector][:3, 3])], q0


# Measured (seed 11, 100 goals): 100% for every limb and start.
@pytest.mark.parametrize(("effector", "base"), [("ankle_l", "pelvis"), ("ankle_r", "pelvis"),
                                                ("wrist_l", "chest"), ("wrist_r", "chest")])
@pytest.mark.parametrize("start", ["rest", "random"])
def test_analytic_reaches_humanoid_limb_goals(effector, base, start):
    reached = 0
    for goals, q0 in humanoid_goals(effector, base, 100, seed=11, start=start):
        result = ik.solve(HUMANOID, goals, q0=q0, method="analytic", base=base)
        check_honest(HUMANOID, goals, result, "analytic")
        reached += result.success
    assert reached >= 95


def test_analytic_without_a_swivel_in_the_hip_limits_says_so_with_its_best():
    # straight behind the hip at its height: the hip's x limit (0.5 rad) forbids it
    fk = HUMANOID.fk(HUMANOID.rest_pose())
    target = fk["hip_l"][:3, 3] + (0.0, 0.0, -0.6)
    goals = [ik.Position("ankle_l", target)]
    result = ik.solve(HUMANOID, goals, method="analytic", base="pelvis")
    check_honest(HUMANOID, goals, result, "analytic")
    assert not result.success and result.status == "local_minimum"
    assert result.iterations == len(_SWIVELS)  # every swivel tried
    assert result.position_error > 0.1
    assert result.position_error == pytest.approx(result.history[1:, 1].min(), abs=1e-12)


def test_analytic_counts_the_joints_that_move_the_effector_point():
    # the ankle's own joint turns the ankle frame's origin about itself: not listed, so the
    # limb is the knee and the hip, and the pelvis above them holds as base= would say
    goals = [ik.Position("ankle_l", HUMANOID.fk(HUMANOID.random_configuration(4))["ankle_l"]
                         [:3, 3])]
    held = ik.solve(HUMANOID, goals, method="analytic")
    np.testing.assert_array_equal(held.q, ik.solve(HUMANOID, goals, method="analytic",
                                                   base="pelvis").q)
    # ... but it moves a point off its origin (the toe): the ankle is then the lower joint
    with pytest.raises(ik.InputError, match=r"moved by 3 joint\(s\) \['ankle_l', 'knee_l', "
                                            r"'hip_l'\], of which the two nearest it make the "
                                            r"limb; upper joint 'knee_l' is a Ball with 1"):
        ik.solve(HUMANOID, [ik.Position("ankle_l", (0.1, 0.2, 0.0), point=(0, -0.06, 0.13))],
                 method="analytic", base="pelvis")
    # a joint locked by its limits moves nothing: the hand's, all three at [0, 0]
    with pytest.raises(ik.InputError, match=r"moved by 1 joint\(s\) \['wrist_l'\]$"):
        ik.solve(HUMANOID, [ik.Position("hand_l", (0.1, 0.2, 0.0), point=(0, -0.1, 0))],
                 method="analytic", base="elbow_l")
    # the knee as effector, a point on its shin: the knee is the hinge of the limb
    goals = [ik.Position("knee_l", (0.1, 0.5, 0.1), point=(0, -0.2, 0))]
    result = ik.solve(HUMANOID, goals, method="analytic", base="pelvis")
    check_honest(HUMANOID, goals, result, "analytic")


def test_closest_euler_solution_is_the_best_of_every_2pi_shift():
    def key(angles, current, lower, upper):  # the rule: least outside the limits, then move
        outside = np.maximum(lower - angles, 0.0) + np.maximum(angles - upper, 0.0)
        return float(outside.sum()), float(np.abs(angles - current).sum())

    rng = np.random.default_rng(3)
    for _ in range(100):
        solutions = [rng.uniform(-8.0, 8.0, 3) for _ in range(2)]
        current = rng.uniform(-4.0, 4.0, 3)
        lower = rng.uniform(-4.0, 0.0, 3)
        upper = lower + rng.uniform(0.0, 6.0, 3)
        brute = min(key(angles + 2.0 * np.pi * np.array(shifts), current, lower, upper)
                    for angles in solutions
                    for shifts in itertools.product(range(-3, 4), repeat=3))
        got = _closest_solution(solutions, current, lower, upper)
        assert any(np.allclose(np.mod(got - angles + np.pi, 2.0 * np.pi), np.pi)
                   for angles in solutions)  # one of the solutions, shifted by 2*pi
        np.testing.assert_allclose(key(got, current, lower, upper), brute, atol=1e-12)


def test_analytic_clamps_to_limits_and_says_so():
    model = leg(ik.Ball(lower=-0.3, upper=0.3))
    target = model.fk(np.array([0.0, 0.0, 0.0, 0.5]))["ankle"][:3, 3] + (0.5, 0.2, 0.0)
    goals = [ik.Position("ankle", target)]
    result = run("analytic", model, goals)
    check_honest(model, goals, result, "analytic")
    assert not result.success
    assert np.any(np.isclose(np.abs(result.q[:3]), 0.3))


@pytest.mark.parametrize(("model", "goals", "scale", "match"), [
    (ARM, [ik.Position("flange", (0.3, 0, 0.5))], None, r"moved by 7 joint"),
    (leg(), [ik.Pose("ankle", np.eye(4))], None, r"got 1 goal\(s\) of kinds \[2\]"),
    (leg(), [ik.Position("ankle", (0, -1, 0)), ik.Position("knee", (0, -1, 0))], None,
     r"got 2 goal\(s\)"),
    (leg(ik.Hinge()), [ik.Position("ankle", (0, -1, 0))], None, "upper joint 'hip'"),
    (leg(), [ik.Position("ankle", (0, -1, 0))], np.array([1.0, 0.0, 1.0, 1.0]),
     "upper joint 'hip'"),
    (leg(), [ik.Position("ankle", (0, -1, 0))], np.array([1.0, 1.0, 1.0, 0.0]),
     r"moved by 1 joint"),
    (leg(ankle=(1.0, 0.0, 0.0)), [ik.Position("ankle", (0, -1, 0))], None, "knee axis"),
    (leg(ik.Ball(lower=(-1, 0, -1), upper=(1, 0, 1))), [ik.Position("ankle", (0, -1, 0))],
     None, r"upper joint 'hip' is a Ball with 2 movable DOF\(s\)"),
    (leg(knee=ik.Ball(lower=(0, -1, 0), upper=(2, 1, 0))), [ik.Position("ankle", (0, -1, 0))],
     None, r"lower joint 'knee' is a Ball with 2 movable DOF\(s\), not one rotation"),
])
def test_analytic_rejects_what_is_not_a_two_bone_problem(model, goals, scale, match):
    with pytest.raises(ik.InputError, match=match):
        run("analytic", model, goals, scale=scale)


def test_analytic_with_base_limits_the_chain_to_the_leg():
    model = legs_on_a_quaternion_root()
    target = model.fk(model.random_configuration(3))["foot_l"][:3, 3]
    goals = [ik.Position("foot_l", target)]
    goal_int, _ = encode_goals(model, goals)
    scale = _scale(model, None, (), "root", [int(f) for f in goal_int[:, 1]])
    result = run("analytic", model, goals, scale=scale)
    check_honest(model, goals, result, "analytic")
    np.testing.assert_array_equal(result.q[:4], model.rest_pose()[:4])


# ----------------------------------------------------------------- contract for every family
ALL_METHODS = ["ccd", "fabrik", "lbfgsb"]


@pytest.mark.parametrize("method", ALL_METHODS)
def test_unreachable_goal_is_reported_honestly(method):
    goals = [ik.Position("flange", (3.0, 0.0, 0.5))]
    result = run(method, ARM, goals, restarts=2)
    check_honest(ARM, goals, result, method)
    assert not result.success
    assert result.status in ("local_minimum", "max_iterations")
    assert result.position_error > 1.5


@pytest.mark.parametrize(("method", "model", "goals"), [
    *[(method, legs_on_a_quaternion_root(),
       [ik.Position("foot_l", (5.0, 0.0, 0.0)), ik.Position("foot_r", (0.3, -0.6, 0.2))])
      for method in ALL_METHODS],
    ("analytic", leg(), [ik.Position("ankle", (0.3, -0.6, 0.2))]),
])
def test_same_input_gives_same_answer(method, model, goals):
    first = run(method, model, goals, restarts=3, seed=4, max_iterations=20)
    second = run(method, model, goals, restarts=3, seed=4, max_iterations=20)
    np.testing.assert_array_equal(first.q, second.q)
    assert first.iterations == second.iterations and first.status == second.status
    np.testing.assert_array_equal(first.history, second.history)


@pytest.mark.parametrize("method", ALL_METHODS)
def test_frozen_dofs_never_move(method):
    target = reachable(ARM, ["flange"], 1, seed=2)[0]
    scale = np.ones(7)
    scale[[0, 3]] = 0.0
    start = ARM.rest_pose()
    result = run(method, ARM, target, q0=start, scale=scale, restarts=3)
    check_honest(ARM, target, result, method)
    assert result.q[0] == start[0] and result.q[3] == start[3]


@pytest.mark.parametrize("method", ALL_METHODS)
def test_time_limit_is_honoured(method):
    goals = [ik.Position("flange", (3.0, 0.0, 0.5))]
    result = run(method, ARM, goals, restarts=10_000, max_iterations=1000,
                 stall_iterations=10_000, time_limit=0.05)
    check_honest(ARM, goals, result, method)
    assert result.status == "time_limit" and not result.success
    assert result.time < 0.5


def test_ccd_cost_never_increases_within_an_attempt():
    for goals in reachable(ARM, ["flange"], 5, seed=8, pose=True):
        result = run("ccd", ARM, goals, restarts=0, max_iterations=40)
        assert np.all(np.diff(result.history[:, 0]) <= 1e-15)


@pytest.mark.parametrize(("method", "model", "effector"), [
    ("ccd", ARM, "flange"), ("fabrik", ball_chain(), "tip"), ("lbfgsb", ARM, "flange")])
def test_history_ends_at_the_answer(method, model, effector):
    goals = reachable(model, [effector], 1, seed=1)[0]
    result = run(method, model, goals, restarts=0, max_iterations=300)
    assert result.success
    last = result.history[-1]
    assert last[1] == pytest.approx(result.position_error, abs=1e-15)
    assert last[0] >= 0.0 and last[2] == 0.0


@pytest.mark.parametrize(("method", "goal"), [
    ("ccd", ik.Aim("flange", (0, 0, 1), (1, 0, 0))),
    ("ccd", ik.Distance("flange", 0.3, target=(0, 0, 0))),
    ("fabrik", ik.Pose("flange", np.eye(4))),
    ("fabrik", ik.Orientation("flange", np.eye(3))),
])
def test_unsupported_goal_kinds_are_rejected(method, goal):
    with pytest.raises(ik.InputError, match="goals only"):
        run(method, ARM, [goal])


def test_lbfgsb_handles_aim_and_distance_goals():
    goals = [ik.Aim("flange", (0, 0, 1), (0.5, 0.3, 0.1)),
             ik.Distance("link4", 0.5, target=(0.0, 0.0, 0.0))]
    result = run("lbfgsb", ARM, goals)
    check_honest(ARM, goals, result, "lbfgsb")
    assert result.success
