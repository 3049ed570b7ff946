"""Solvers property-tested on random figures and awkward goals: never NaN, never out of limits.

Random trees of every compiled joint type (1 to 60 DOFs), random goals including unreachable
ones, goals at the base, a straight (singular) arm, zero-length bones, duplicate and
conflicting goals and extreme weights.
"""

import threading
import time

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import iksolve as ik
from iksolve.solvers import STATUSES
from strategies import random_models

COMPILED = ("dls", "lm", "pinv", "cg", "sdls", "transpose")
KINDS = ("fixed", "hinge", "prismatic", "ball", "spherical", "translation", "free", "mimic",
         "channels")


def _quaternions_unit(model, q):
    return all(abs(np.linalg.norm(q[i:i + 4]) - 1) < 1e-9 for i in model._quat_q)


def _check(model, result, tolerance=1e-4, angle_tolerance=1e-3):
    assert np.isfinite(result.q).all()
    assert model.within_limits(result.q) and _quaternions_unit(model, result.q)
    assert result.status in STATUSES
    met = result.position_error <= tolerance and result.angle_error <= angle_tolerance
    assert result.success == met
    assert (result.status == "converged") == result.success


@st.composite
def goal_sets(draw, model):
    """1-4 goals of random kinds on random frames, some unreachable, some with huge weights."""
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    goals = []
    for _ in range(draw(st.integers(1, 4))):
        frame = model.joint_names[rng.integers(len(model.joint_names))]
        weight = float(draw(st.sampled_from([1.0, 1e-6, 1e6, 0.3])))
        fk = model.fk(model.random_configuration(rng))[frame]
        target = fk[:3, 3] * draw(st.sampled_from([1.0, 1.0, 100.0]))  # sometimes far away
        kind = draw(st.sampled_from(["position", "pose", "orientation", "aim", "distance"]))
        if kind == "position":
            goals.append(ik.Position(frame, target, weight=weight))
        elif kind == "pose":
            pose = fk.copy()
            pose[:3, 3] = target
            goals.append(ik.Pose(frame, pose, weight=weight))
        elif kind == "orientation":
            goals.append(ik.Orientation(frame, fk, weight=weight))
        elif kind == "aim":
            goals.append(ik.Aim(frame, axis=rng.normal(size=3), point=target, weight=weight))
        else:
            goals.append(ik.Distance(frame, float(rng.uniform(0, 2)), target=target,
                                     weight=weight))
    if draw(st.booleans()):
        goals.append(goals[0])  # a duplicate goal on one effector
    return goals


@settings(max_examples=40, deadline=None)
@given(st.data(), st.sampled_from(COMPILED))
def test_random_models_and_goals(data, method):
    model = data.draw(random_models(max_frames=12, kinds=KINDS))
    goals = data.draw(goal_sets(model))
    result = ik.solve(model, goals, method=method, max_iterations=20, restarts=1)
    _check(model, result)


def _chain(length, bone=0.3):
    builder = ik.ModelBuilder(f"chain{length}")
    parent = None
    for i in range(length):
        offset = (0.0, 0.0, 0.0) if i == 0 else (0.0, bone if i % 7 else 0.0, 0.0)
        builder.add(f"j{i}", ik.Ball(lower=-2, upper=2), parent=parent, offset=offset)
        parent = f"j{i}"
    builder.add("tip", parent=parent, offset=(0, bone, 0))
    return builder.build()


def test_sixty_dofs_with_zero_length_bones():
    model = _chain(20)  # 60 DOFs; every 7th bone has zero length
    assert model.dof_count == 60
    target = model.fk(model.random_configuration(3))["tip"][:3, 3]
    for method in COMPILED:
        result = ik.solve(model, [ik.Position("tip", target)], method=method, max_iterations=30)
        _check(model, result)


def test_goal_at_the_base_and_at_a_singularity():
    model = _chain(3)
    straight_up = model.fk(np.zeros(9))["tip"][:3, 3] * 1.0  # arm fully stretched: singular
    for method in COMPILED:
        for target in (np.zeros(3), straight_up, straight_up * 1.0001):
            result = ik.solve(model, [ik.Position("tip", target)], method=method,
                              q0=np.zeros(9), max_iterations=30)
            _check(model, result)


def test_conflicting_goals_fail_honestly():
    model = _chain(3)
    goals = [ik.Position("tip", (0.5, 0.0, 0.0)), ik.Position("tip", (-0.5, 0.0, 0.0))]
    for method in COMPILED:
        result = ik.solve(model, goals, method=method, max_iterations=30)
        _check(model, result)
        assert not result.success


def test_time_limits_are_honoured_within_a_few_milliseconds():
    model = _chain(20)
    goal = [ik.Position("tip", (50.0, 0.0, 0.0))]  # unreachable: runs until the limit
    for method in ("dls", "sdls", "pinv"):
        ik.solve(model, goal, method=method, max_iterations=1)  # compiled before timing
        start = time.perf_counter()
        result = ik.solve(model, goal, method=method, time_limit=0.02, restarts=10_000,
                          max_iterations=10_000, stall_iterations=10_000)
        elapsed = time.perf_counter() - start
        assert result.status == "time_limit"
        assert elapsed < 0.02 + 0.005  # about 0.3 ms over on a quiet machine


def test_solve_and_batch_from_several_threads_on_one_model():
    from iksolve.figures import arm7

    model = arm7()
    rng = np.random.default_rng(0)
    targets = np.stack([model.fk(model.random_configuration(rng))["flange"] for _ in range(40)])
    expected = [ik.solve(model, [ik.Pose("flange", t)]).q for t in targets[:8]]
    expected_batch = ik.solve_batch(model, "flange", targets).q
    failures = []

    def work(k):
        try:
            for i, target in enumerate(targets[:8]):
                q = ik.solve(model, [ik.Pose("flange", target)]).q
                if not np.array_equal(q, expected[i]):
                    failures.append(("solve", k, i))
            if not np.array_equal(ik.solve_batch(model, "flange", targets).q, expected_batch):
                failures.append(("batch", k))
        except Exception as err:  # reported below
            failures.append(("error", k, repr(err)))

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert failures == []


def test_python_families_honour_time_limits_too():
    model = _chain(20)
    for method in ("ccd", "fabrik", "lbfgsb"):
        ik.solve(model, [ik.Position("tip", (0.1, 0.2, 0.0))], method=method, max_iterations=1)
        start = time.perf_counter()
        result = ik.solve(model, [ik.Position("tip", (50.0, 0.0, 0.0))], method=method,
                          time_limit=0.02, restarts=10_000, max_iterations=10_000,
                          stall_iterations=10_000)
        elapsed = time.perf_counter() - start
        assert result.status == "time_limit"
        assert elapsed < 0.02 + 0.01, method  # one joint update over (~0.2 ms) when quiet


@settings(max_examples=15, deadline=None)
@given(random_models(max_frames=6), st.integers(0, 2**31))
def test_lbfgsb_on_every_joint_type_including_custom(model, seed):
    rng = np.random.default_rng(seed)
    frame = model.joint_names[rng.integers(len(model.joint_names))]
    target = model.fk(model.random_configuration(rng))[frame][:3, 3]
    result = ik.solve(model, [ik.Position(frame, target)], method="lbfgsb", max_iterations=30,
                      restarts=0)
    _check(model, result)


def test_a_figure_with_nothing_to_move_answers_with_its_start():
    builder = ik.ModelBuilder()
    builder.add("base")
    builder.add("tip", parent="base", offset=(1, 0, 0))
    model = builder.build()
    for method in (*COMPILED, "ccd", "fabrik", "lbfgsb"):
        reached = ik.solve(model, [ik.Position("tip", (1, 0, 0))], method=method)
        missed = ik.solve(model, [ik.Position("tip", (2, 0, 0))], method=method)
        assert reached.success and reached.iterations == 0
        assert not missed.success and missed.status == "local_minimum"


LEGS = ik.ModelBuilder("legs")
LEGS.add("root", ik.Translation3(lower=-1.0, upper=1.0))
for _side, _x in (("l", -0.2), ("r", 0.2)):
    LEGS.add(f"hip_{_side}", ik.Ball(lower=-1.5, upper=1.5), parent="root", offset=(_x, 0, 0))
    LEGS.add(f"knee_{_side}", ik.Hinge((1, 0, 0), lower=0, upper=2.5), parent=f"hip_{_side}",
             offset=(0, -0.45, 0))
    LEGS.add(f"foot_{_side}", parent=f"knee_{_side}", offset=(0, -0.45, 0))
LEGS = LEGS.build()
_EYE = np.eye(4)
_EYE[:3, :3] = np.diag([1.0, -1.0, -1.0])  # looking down -z from 3 m above the figure
_EYE[:3, 3] = (0.0, -0.5, 3.0)
CAMERA = ik.Camera(_EYE, focal=800.0)
STEP_OPTIONS = {"max_step": st.floats(0.01, 2.0), "target_clamp": st.floats(0.005, 1.0),
                "rest_weight": st.floats(0.0, 0.2)}
COMMON_OPTIONS = {"time_limit": st.floats(0.001, 0.05), "max_iterations": st.integers(1, 40),
                  "max_total_iterations": st.integers(1, 200), "restarts": st.integers(0, 5),
                  "tolerance": st.floats(1e-6, 1e-2), "seed": st.integers(0, 100)}


@settings(deadline=None)  # (the profile's 60 examples; benchmarks/fuzz_options.py runs more)
@given(st.sampled_from(("dls", "lm", "pinv", "cg", "sdls", "transpose", "ccd", "fabrik",
                        "lbfgsb")), st.data())
def test_every_option_combination_gives_an_input_error_or_an_honest_answer(method, data):
    options = {}
    for name, values in {**COMMON_OPTIONS, **STEP_OPTIONS}.items():
        if data.draw(st.booleans(), label=f"use {name}"):
            options[name] = data.draw(values, label=name)
    chains = data.draw(st.sampled_from(({}, {"frozen": ["hip_r"]}, {"base": "root"},
                                        {"base": "root", "separate": True})), label="chains")
    if data.draw(st.booleans(), label="use camera"):  # position goals stop on the screen
        options["camera"] = CAMERA
        options["pixel_tolerance"] = data.draw(st.floats(0.5, 20.0), label="pixels")
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31), label="goals"))
    reach = LEGS.fk(LEGS.random_configuration(rng))
    goals = [ik.Position("foot_l", reach["foot_l"][:3, 3] + rng.normal(0, 0.3, 3)),
             ik.Position("foot_r", reach["foot_r"][:3, 3])]
    try:
        start = time.perf_counter()
        result = ik.solve(LEGS, goals, method=method, **options, **chains)
        took = time.perf_counter() - start
    except ik.InputError as error:  # refused step options name option and method
        assert method in ("ccd", "fabrik", "lbfgsb") and "does not take" in str(error)
        return
    if "camera" in options:  # the goals' tolerances are the pixels' world sizes
        assert np.isfinite(result.q).all() and LEGS.within_limits(result.q)
        assert (result.status == "converged") == result.success
        fk, pixels = LEGS.fk(result.q), options["pixel_tolerance"]
        errors = [np.linalg.norm(fk[g.effector][:3, 3] - g.target) for g in goals]
        allowed = [CAMERA.world_tolerance(g.target, pixels) for g in goals]
        assert result.success == all(e <= a for e, a in zip(errors, allowed, strict=True))
        if result.success:  # then the screen error is within the pixels, to first order
            second_order = 1.0 + 2.0 * pixels / CAMERA.focal  # (the error over the depth)
            for g in goals:
                seen = CAMERA.project(fk[g.effector][:3, 3]) - CAMERA.project(g.target)
                assert np.linalg.norm(seen) <= pixels * second_order
    else:
        _check(LEGS, result, options.get("tolerance", 1e-4))
    if "max_total_iterations" in options and not chains.get("separate"):
        assert result.iterations <= options["max_total_iterations"]
    if "time_limit" in options:  # held within a step and the set-up; the slack is for this
        assert took < options["time_limit"] + 1.0  # VM's pauses (one of 0.3 s seen in 20,000)
