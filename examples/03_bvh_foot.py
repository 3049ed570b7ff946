"""Edit motion capture: lift one foot in one frame of a BVH clip and write the clip back.

Shows `ik.load_bvh`, a position goal on a foot, `base=` to move only the leg (the DOFs
between the root and the foot; the root and everything else keep their values), and
`ik.save_bvh`. Lengths are the file's own units: centimetres for most clips, but a CMU
clip's unit is about 5.6 cm (so `--lift 1` there). Without a clip argument the example makes
a tiny two-legged clip in code (centimetres, y up): no file ships with iksolve for this.

Run:
    python examples/03_bvh_foot.py [CLIP.bvh] [--frame 0] [--foot LeftToeBase] [--lift 5]
                                   [--out foot_lifted.bvh] [--force]

Exit status 0 when the foot reached its goal, 1 when not (OUT then holds the closest pose
found), 2 for bad arguments or when OUT exists (without --force).
"""

import argparse
import sys
from pathlib import Path

import numpy as np

import iksolve as ik

ROT = ("Zrotation", "Xrotation", "Yrotation")


def tiny_clip() -> tuple[ik.Model, ik.Motion]:
    """Hips and two legs (cm, y up), ten frames standing with the knees a little bent."""
    b = ik.ModelBuilder("tiny_legs")
    b.add("Hips", ik.Channels(("Xposition", "Yposition", "Zposition", *ROT)))
    for side, x in (("Left", 9.0), ("Right", -9.0)):
        b.add(f"{side}UpLeg", ik.Channels(ROT), parent="Hips", offset=(x, 0, 0))
        b.add(f"{side}Leg", ik.Channels(ROT), parent=f"{side}UpLeg", offset=(0, -44, 0))
        b.add(f"{side}Foot", ik.Channels(ROT), parent=f"{side}Leg", offset=(0, -42, 0))
        b.add(f"{side}ToeBase", ik.Channels(ROT), parent=f"{side}Foot", offset=(0, -6, 14))
        b.add(f"{side}ToeBase_end", parent=f"{side}ToeBase", offset=(0, 0, 5))  # End Site
    model = b.build()
    frame = np.zeros(model.config_size)
    for dof, value in (("Hips.Yposition", 93.0), ("LeftUpLeg.Xrotation", -0.15),
                       ("LeftLeg.Xrotation", 0.3), ("RightUpLeg.Xrotation", -0.15),
                       ("RightLeg.Xrotation", 0.3)):
        frame[model.dof_names.index(dof)] = value
    return model, ik.Motion(np.tile(frame, (10, 1)), 1 / 30, model.dof_names)


parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("clip", nargs="?", type=Path, help="a .bvh file (default: a tiny clip)")
parser.add_argument("--frame", type=int, default=0, help="the frame to edit")
parser.add_argument("--foot", default="LeftToeBase", help="the frame to lift")
parser.add_argument("--lift", type=float, default=5.0, help="how far up (+y), file units")
parser.add_argument("--out", type=Path, default=Path("foot_lifted.bvh"), help="output .bvh")
parser.add_argument("--force", action="store_true", help="replace OUT if it exists")
args = parser.parse_args()
if args.out.exists() and not args.force:
    parser.error(f"{args.out} exists; pass --force to replace it")
model, motion = ik.load_bvh(args.clip) if args.clip else tiny_clip()
if args.foot not in model.effector_names or not 0 <= args.frame < motion.frame_count:
    parser.error(f"the clip has {motion.frame_count} frames and these joints: "
                 f"{' '.join(model.effector_names)}")
root = model.joint_names[0]
q_frame = motion.frames[args.frame]
p_world_foot = model.fk(q_frame)[args.foot][:3, 3]
p_world_goal = p_world_foot + (0.0, args.lift, 0.0)
print(f"{args.clip or 'tiny clip'}: {motion.frame_count} frames; frame {args.frame}, "
      f"{args.foot} at {np.round(p_world_foot, 3)}, asked {np.round(p_world_goal, 3)}")

r = ik.solve(model, ik.Position(args.foot, p_world_goal), q0=q_frame, base=root)
reached = model.fk(r.q)[args.foot][:3, 3]
moved = dict.fromkeys(name.split(".")[0]  # the joints whose values changed, in order
                      for name, a, b in zip(model.dof_names, q_frame, r.q, strict=True) if a != b)
print(f"reached {np.round(reached, 3)}: error {r.position_error:.2e} file units")
print(f"success: {r.success}, status {r.status}, {r.iterations} iterations; "
      f"moved joints: {' '.join(moved)}")

frames = motion.frames.copy()
frames[args.frame] = r.q
ik.save_bvh(args.out, model, ik.Motion(frames, motion.frame_time, motion.dof_names))
print(f"wrote {args.out}")
sys.exit(0 if r.success else 1)
