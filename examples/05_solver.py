"""A reusable `ik.Solver`: set the problem up once, then solve goal after goal.

Shows `ik.Solver(model, method, **options)` made once and `solver.solve(goals, q0)`
called 200 times along a path (the flange of the built-in `arm7` tracing a figure eight,
metres), each solve warm-started from the previous answer, as a controller or an
animation loop would; prints the time per solve, and the same loop through `ik.solve`
(which gives the same answers) for comparison.

Run:
    python examples/05_solver.py

Exit status 0 when every goal is reached, 1 otherwise.
"""

import sys
import time

import numpy as np

import iksolve as ik
from iksolve.figures import arm7

model = arm7()
solver = ik.Solver(model, method="dls", tolerance=1e-5)
q_rest = model.rest_pose()
T_world_start = model.fk(q_rest)["flange"]
T_world_goals = np.repeat(T_world_start[None], 200, axis=0)
s = np.linspace(0.0, 2 * np.pi, len(T_world_goals))
T_world_goals[:, 1, 3] += 0.08 * np.sin(s)  # a figure eight in the y-z plane
T_world_goals[:, 2, 3] += 0.04 * np.sin(2 * s)


def track(solve) -> tuple[np.ndarray, list[ik.Result]]:
    """Solve every goal in order from the previous answer: seconds per solve, results."""
    q, seconds, results = q_rest, [], []
    for T_world_goal in T_world_goals:
        goals = [ik.Pose("flange", T_world_goal)]
        start = time.perf_counter()
        r = solve(goals, q)
        seconds.append(time.perf_counter() - start)
        q = r.q  # warm start: the next goal is close to this one
        results.append(r)
    return np.array(seconds), results


solver.solve([ik.Pose("flange", T_world_start)])  # load the compiled code: not timed
seconds, results = track(solver.solve)
reached = np.array([r.success for r in results])
iterations = np.array([r.iterations for r in results])
print(f"{len(results)} warm-started pose solves with one Solver (method dls, tolerance 1e-5 m)")
print(f"time per solve: mean {seconds.mean() * 1e6:.0f} us, median "
      f"{np.median(seconds) * 1e6:.0f} us, max {seconds.max() * 1e6:.0f} us")
print(f"iterations per solve: mean {iterations.mean():.1f}, max {iterations.max()}; worst "
      f"position error {max(r.position_error for r in results) * 1e3:.4f} mm")
plain, _ = track(lambda goals, q: ik.solve(model, goals, q, method="dls", tolerance=1e-5))
print(f"the same loop through ik.solve: mean {plain.mean() * 1e6:.0f} us per solve")
print(f"success: {bool(reached.all())} ({reached.sum()} of {len(results)} reached)")

sys.exit(0 if reached.all() else 1)
