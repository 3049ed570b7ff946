"""Collision shapes of animated figures: a ``.skel`` joint's box, a BVH joint's bones.

* ``.skel``: a joint's ``boxmin``/``boxmax`` corners (the course's default +-0.1 where the
  file gives none) are a `Box` in the joint's frame, its edges along the frame's axes. A
  corner that is larger than the other on some axis (student files have them) is read as
  the other corner; a box flat on some axis holds nothing and gives no shape.
* BVH: each bone, from a joint to a child's ``OFFSET`` (an End Site counts as a child), is
  a `Capsule` in the joint's frame from the joint's origin to the child's offset, of
  radius `BONE_RADIUS` times the bone's length. A child at the joint's own origin (CMU's
  hip and shoulder joints) gives no bone. Bones are taken at the rest offsets; position
  channels of joints below the root do not stretch them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..shapes import Box, Capsule

BONE_RADIUS = 0.15
"""A BVH bone capsule's radius, as a share of the bone's length."""


def skel_box(boxmin: Sequence[float], boxmax: Sequence[float]) -> tuple[Box, ...]:
    """The `Box` between two corners (3,) each in a joint's frame; none where it is flat."""
    corners = np.array([boxmin, boxmax], dtype=float)
    low, high = 0.5 * corners.min(axis=0), 0.5 * corners.max(axis=0)  # halved: no overflow
    half = high - low
    if (half <= 0.0).any():  # flat (or thinner than the smallest float)
        return ()
    pose = np.eye(4)
    pose[:3, 3] = low + high
    return (Box(pose, half),)


def bvh_bones(child_offsets: Sequence[Sequence[float]]) -> tuple[Capsule, ...]:
    """The bone capsules of a joint whose children sit at `child_offsets` (3,) each."""
    bones = []
    for offset in child_offsets:
        end = np.asarray(offset, dtype=float)
        length = float(np.linalg.norm(end))
        if length > 0.0:
            bones.append(Capsule((0.0, 0.0, 0.0), end, BONE_RADIUS * length))
    return tuple(bones)
