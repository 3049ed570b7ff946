"""Microseconds per iteration and per call of the compiled solve loop (`kernels.solve.solve`).

For the 7-DOF arm (one Pose goal) and the wasp skeleton (six foot Position goals), times:

- FK + goal Jacobian kernel pairs in a compiled loop (the floor of one iteration);
- `kernels.solve.solve` called from a compiled loop with prepared arrays, on an unreachable
  goal with stalling off and no restarts: the per-iteration cost is the slope between a long
  and a one-iteration solve, the start-up cost what a one-iteration solve pays beyond it.

Every number is the minimum over ``--repeats`` runs (the machine may be shared).
Run: ``python benchmarks/bench_iteration.py [--iterations N] [--repeats R]``.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np
from numba import njit

import iksolve as ik
from iksolve.figures import arm7
from iksolve.goals import encode_goals
from iksolve.kernels import goals as kgoals
from iksolve.kernels import kinematics as kin
from iksolve.kernels import solve as ks
from iksolve.solvers import jacobian as sj
from iksolve.solvers.options import Options, stiffness_of

WASP = Path(__file__).resolve().parents[2] / "shared" / "data" / "skel" / "wasp.skel"
METHODS = ("dls", "lm", "pinv", "cg", "sdls", "transpose")


@njit
def _fk_jacobian_loop(q, joint_int, origin, prim_int, prim_flt, col_int, col_mult, goal_int,
                      goal_flt, reps):
    """FK + stacked goal Jacobian at q, `reps` times; returns a checksum."""
    nj, nc, nv = joint_int.shape[0], col_int.shape[0], col_int.shape[0]
    rows = kgoals.goal_rows(goal_int)
    world = np.empty((nj, 4, 4))
    col_axis = np.empty((nc, 3))
    col_point = np.empty((nc, 3))
    jac = np.empty((rows[-1], nv))
    scratch = np.empty((6, nv))
    scratch2 = np.empty((6, nv))
    empty = np.empty((0, 4, 4))
    total = 0.0
    for _ in range(reps):
        kin.forward_kinematics(q, joint_int, origin, prim_int, prim_flt, empty, empty, world,
                               col_axis, col_point)
        kgoals.goal_jacobian(world, joint_int, col_int, col_mult, col_axis, col_point,
                             goal_int, goal_flt, rows, jac, scratch, scratch2)
        total += jac[0, 0]
    return total


@njit
def _solve_loop(reps, args):
    """`reps` solves with the argument tuple of `kernels.solve.solve`; the total iterations."""
    total = 0
    info = args[-2]
    for _ in range(reps):
        ks.solve(*args)
        total += info[1]
    return total


def _solve_args(model: ik.Model, goals: list[ik.Goal], method: str,
                iterations: int) -> tuple:
    """The arguments of `kernels.solve.solve`, from the `Plan` that `ik.solve` runs."""
    opts = Options.from_kwargs(dict(max_iterations=iterations, restarts=0,
                                    stall_iterations=10**9, min_progress=1e-300,
                                    plateau_steps=0), method)
    goal_int, goal_flt = encode_goals(model, goals)
    plan = sj.make_plan(model, method, opts, 1.0 / stiffness_of(model, opts.stiffness))
    q0 = model.rest_pose()
    return (q0, *plan.model_arrays, *plan.search, goal_int, goal_flt, *plan.params, q0.copy(),
            np.zeros((iterations + 1, 3)), np.zeros(6, dtype=np.int64),  # (one attempt)
            np.empty((goal_int.shape[0], 2)))


def _min_time(fn, repeats: int) -> float:  # type: ignore[no-untyped-def]
    """Smallest wall time [s] of `repeats` calls of fn()."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def _time_fk_jacobian(model: ik.Model, goals: list[ik.Goal], repeats: int) -> float:
    """[us] per FK + goal Jacobian."""
    goal_int, goal_flt = encode_goals(model, goals)
    args = (model.rest_pose(), model._joint_int, model._origin, model._prim_int,
            model._prim_flt, model._col_int, model._col_mult, goal_int, goal_flt)
    reps = 20000
    _fk_jacobian_loop(*args, 1)
    return _min_time(lambda: _fk_jacobian_loop(*args, reps), repeats) / reps * 1e6


def _time_solve(model: ik.Model, goals: list[ik.Goal], method: str, iterations: int,
                repeats: int) -> tuple[float, float, int]:
    """([us] per iteration, [us] start-up per call, iterations of the long solve)."""
    long_args = _solve_args(model, goals, method, iterations)
    short_args = _solve_args(model, goals, method, 1)
    _solve_loop(1, long_args)
    long_reps = max(1, 20000 // iterations)
    short_reps = 20000
    n_long = _solve_loop(1, long_args)
    n_short = _solve_loop(1, short_args)
    t_long = _min_time(lambda: _solve_loop(long_reps, long_args), repeats) / long_reps
    t_short = _min_time(lambda: _solve_loop(short_reps, short_args), repeats) / short_reps
    per_iteration = (t_long - t_short) / max(n_long - n_short, 1)
    startup = t_short - n_short * per_iteration
    return per_iteration * 1e6, startup * 1e6, n_long


def _cases() -> list[tuple[str, ik.Model, list[ik.Goal]]]:
    """(name, model, unreachable goals) per figure."""
    arm = arm7()
    far = np.eye(4)
    far[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    far[:3, 3] = (3.0, 2.0, 1.0)
    cases = [("arm7 pose", arm, [ik.Pose("flange", far)])]
    if WASP.exists():
        wasp = ik.load(WASP)
        feet = [n for n in wasp.joint_names if n.startswith("knee")]
        fk = wasp.fk(wasp.rest_pose())
        goals = [ik.Position(f, fk[f][:3, 3] + (50.0, 0.0, 0.0)) for f in feet]
        cases.append(("wasp 6 feet", wasp, goals))
    return cases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--iterations", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--methods", default=",".join(METHODS))
    args = parser.parse_args()
    print(f"{platform.machine()}, python {platform.python_version()}; min of {args.repeats}")
    print(f"| {'figure':<12} | {'kernel':<12} | {'us/iter':>8} | {'start-up us':>11} | "
          f"{'iters':>5} |")
    print(f"|{'-' * 14}|{'-' * 14}|{'-' * 10}|{'-' * 13}|{'-' * 7}|")
    for name, model, goals in _cases():
        us = _time_fk_jacobian(model, goals, args.repeats)
        print(f"| {name:<12} | {'fk+jacobian':<12} | {us:8.3f} | {'':>11} | {'':>5} |")
        for method in args.methods.split(","):
            per, startup, n = _time_solve(model, goals, method, args.iterations, args.repeats)
            print(f"| {name:<12} | {method:<12} | {per:8.3f} | {startup:11.3f} | {n:5d} |")


if __name__ == "__main__":
    main()
