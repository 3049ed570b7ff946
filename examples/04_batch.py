"""Many goals at once: `ik.solve_batch` over all cores, then along a trajectory.

Shows 2000 random reachable flange poses of the built-in 7-DOF arm (`arm7`, metres) solved
in parallel, with the goals per second, the success rate and the mean iterations; then a
short path (the flange drawing a circle 10 cm across, orientation held) solved in order with
`trajectory=True`, each target warm-started from the previous answer.

Run:
    python examples/04_batch.py

Exit status 0 when at least 99% of the random poses and every trajectory point are reached,
1 otherwise.
"""

import sys
import time

import numpy as np

import iksolve as ik
from iksolve.figures import arm7

model = arm7()
count = 2000
T_world_goals = np.stack([model.fk(model.random_configuration(seed=s))["flange"]
                          for s in range(count)])  # (N, 4, 4), each reachable
ik.solve_batch(model, "flange", T_world_goals[:16])  # load the compiled code: not timed

start = time.perf_counter()
b = ik.solve_batch(model, "flange", T_world_goals)
seconds = time.perf_counter() - start
rate = b.success.mean()
print(f"batch: {count} pose goals in {seconds * 1e3:.0f} ms ({count / seconds:,.0f} goals/s)")
print(f"batch: success rate {rate:.2%}, mean iterations {b.iterations.mean():.1f}, "
      f"worst error {b.position_error.max() * 1e3:.4f} mm, "
      f"{np.degrees(b.angle_error.max()):.4f} deg")
statuses, counts = np.unique(b.status, return_counts=True)
print("batch: status " + ", ".join(f"{s} {n}" for s, n in zip(statuses, counts, strict=True)))

# A trajectory: the flange draws a circle 10 cm across in the x-y plane, keeping its orientation.
q_rest = model.rest_pose()
T_world_start = model.fk(q_rest)["flange"]
angles = np.linspace(0.0, 2 * np.pi, 60)
path = np.repeat(T_world_start[None], len(angles), axis=0)
path[:, 0, 3] += 0.05 * (np.cos(angles) - 1.0)
path[:, 1, 3] += 0.05 * np.sin(angles)
t = ik.solve_batch(model, "flange", path, q0=q_rest, trajectory=True)
jump = np.abs(np.diff(np.vstack([q_rest, t.q]), axis=0)).max()
print(f"trajectory: {len(path)} points, all reached: {bool(t.success.all())}, "
      f"mean iterations {t.iterations.mean():.1f}, largest joint step {np.degrees(jump):.2f} deg")

sys.exit(0 if rate >= 0.99 and t.success.all() else 1)
