"""A real robot from URDF: the Franka Panda hand to a full pose, solved with `lm`.

Shows `ik.load` on a URDF cut to a chain (`tip=`), a pose goal (position and orientation)
made from the forward kinematics of a random configuration, so it is known to be
reachable, and the answer's joint values by DOF name, checked against the joint limits.
The URDF comes from the `example-robot-data` package (the test dependency of iksolve).

Run:
    python examples/02_robot_urdf.py

Exit status 0 when the pose is reached within limits, 1 when not, 2 when
example-robot-data is not installed.
"""

import importlib.metadata
import sys
from pathlib import Path

import numpy as np

import iksolve as ik

try:
    dist = importlib.metadata.distribution("example-robot-data")
except importlib.metadata.PackageNotFoundError:
    print("this example needs the Panda URDF: pip install example-robot-data", file=sys.stderr)
    sys.exit(2)
robots = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
urdf = robots / "panda_description" / "urdf" / "panda.urdf"
if not urdf.is_file():
    print(f"no Panda URDF at {urdf}: pip install example-robot-data", file=sys.stderr)
    sys.exit(2)

model = ik.load(urdf, tip="panda_hand")  # the 7-DOF arm; the fingers are cut away
print(f"{model.name}: {model.dof_count} DOFs {model.dof_names[0]} .. {model.dof_names[-1]}")

T_world_goal = model.fk(model.random_configuration(seed=7))["panda_hand"]
r = ik.solve(model, [ik.Pose("panda_hand", T_world_goal)], method="lm")

T_world_hand = model.fk(r.q)["panda_hand"]
rotvec = ik.geometry.matrix_to_rotvec(T_world_goal[:3, :3])
print(f"asked panda_hand at {np.round(T_world_goal[:3, 3], 4)} m, "
      f"rotation vector {np.round(rotvec, 3)} rad")
print(f"reached {np.round(T_world_hand[:3, 3], 4)} m: position error "
      f"{r.position_error * 1e3:.4f} mm, angle error {np.degrees(r.angle_error):.4f} deg")
print(f"success: {r.success}, status {r.status}, {r.iterations} iterations, "
      f"{r.restarts} restarts, {r.time * 1e3:.2f} ms")

inside = (model.lower <= r.q) & (r.q <= model.upper)
for name, value, lo, hi, ok in zip(model.dof_names, r.q, model.lower, model.upper, inside,
                                   strict=True):
    print(f"  {name:<13} {value:+.4f} rad  in [{lo:+.4f}, {hi:+.4f}]  {'ok' if ok else 'OUT'}")
print(f"within limits: {bool(inside.all())}")

sys.exit(0 if r.success and inside.all() else 1)
