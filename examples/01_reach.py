"""Reach with the built-in humanoid: one hand, then both hands with both feet planted.

Shows goals on named frames, several goals stacked into one solve, and the per-goal
errors of the result (`Result.goal_errors`). The humanoid is y-up, in metres.

Run:
    python examples/01_reach.py

Exit status 0 when both solves reach their goals, 1 otherwise.
"""

import sys

import numpy as np

import iksolve as ik
from iksolve.figures import humanoid


def report(title: str, goals: list[ik.Goal], r: ik.Result) -> None:
    """Print what was asked, what was reached, and the error of each goal."""
    print(f"{title}: success: {r.success}, status {r.status}, {r.iterations} iterations, "
          f"{r.time * 1e3:.2f} ms")
    for goal, (pos_err, ang_err) in zip(goals, r.goal_errors, strict=True):
        kind = type(goal).__name__
        angle = "" if ang_err < 0 else f", angle error {np.degrees(ang_err):.3f} deg"
        print(f"  {kind:<8} {goal.effector:<8} position error {pos_err * 1e3:.3f} mm{angle}")


model = humanoid()
T_world_frame = model.fk(model.rest_pose())  # {frame name: 4x4 world pose} at rest

# 1. The right hand reaches a point forward and up; every joint may move.
p_world_target = np.array([-0.35, 1.25, 0.35])
reach = [ik.Position("hand_r", p_world_target)]
r1 = ik.solve(model, reach)
p_world_hand = model.fk(r1.q)["hand_r"][:3, 3]
print(f"asked hand_r at {np.round(p_world_target, 3)}, reached {np.round(p_world_hand, 4)}")
report("one hand", reach, r1)

# 2. Both feet stay where they are (pose goals at their rest poses) while both hands reach.
planted = [ik.Pose(foot, T_world_frame[foot]) for foot in ("ankle_l", "ankle_r")]
hands = [ik.Position("hand_r", (-0.3, 1.3, 0.3)), ik.Position("hand_l", (0.35, 1.0, 0.45))]
r2 = ik.solve(model, planted + hands)
report("feet planted, both hands", planted + hands, r2)

sys.exit(0 if r1.success and r2.success else 1)
