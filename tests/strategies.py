"""Hypothesis strategies: random trees of random joint types."""

import numpy as np
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import iksolve as ik

JOINT_KINDS = ("fixed", "hinge", "prismatic", "ball", "spherical", "translation", "free",
               "custom", "mimic", "channels")
EULER_ORDERS = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx")


def _helix(q: np.ndarray) -> np.ndarray:
    """A 2-DOF custom joint: a twist about a tilted axis coupled with a slide."""
    out = np.eye(4)
    out[:3, :3] = Rotation.from_rotvec([0.3 * q[0], q[0] + 0.2 * q[1], 0.1]).as_matrix()
    out[:3, 3] = [0.1 * q[1], 0.05 * np.sin(q[0]), 0.2 * q[0] * q[1]]
    return out


def make_joint(kind: str, rng: np.random.Generator, leaders: list[str]) -> ik.Joint:
    """A joint of `kind` with random axis, limits and rest values."""
    axis = rng.normal(size=3)
    if kind == "fixed":
        return ik.Fixed()
    if kind == "hinge":
        return ik.Hinge(axis, lower=-rng.uniform(0.1, 3), upper=rng.uniform(0.1, 3))
    if kind == "prismatic":
        return ik.Prismatic(axis, lower=-0.5, upper=rng.uniform(0.0, 1.0))
    if kind == "ball":
        return ik.Ball(EULER_ORDERS[rng.integers(6)], lower=-2.0, upper=2.0,
                       intrinsic=bool(rng.integers(2)))
    if kind == "spherical":
        return ik.Spherical()
    if kind == "translation":
        return ik.Translation3(lower=-1.0, upper=1.0)
    if kind == "free":
        return ik.Free()
    if kind == "custom":
        return ik.Custom(_helix, 2, lower=-1.0, upper=1.0)
    if kind == "channels":
        names = ["Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"]
        picked = [names[i] for i in rng.permutation(6)[: rng.integers(1, 7)]]
        return ik.Channels(picked, lower=-1.0, upper=1.0)
    if kind == "mimic" and leaders:
        return ik.Mimic(leaders[rng.integers(len(leaders))], axis=axis,
                        multiplier=rng.uniform(-2, 2), offset=rng.uniform(-0.5, 0.5),
                        revolute=bool(rng.integers(2)))
    return ik.Hinge(axis)


@st.composite
def random_models(draw, max_frames: int = 7, kinds: tuple[str, ...] = JOINT_KINDS) -> ik.Model:
    """A random tree (1..max_frames frames) of random joint types and random origins."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    count = draw(st.integers(1, max_frames))
    frame_kinds = draw(st.lists(st.sampled_from(kinds), min_size=count, max_size=count))
    builder = ik.ModelBuilder(f"random{seed}")
    names: list[str] = []
    leaders: list[str] = []
    for i, kind in enumerate(frame_kinds):
        name = f"f{i}"
        parent = names[rng.integers(len(names))] if names else None
        joint = make_joint(kind, rng, leaders)
        rotation = Rotation.random(random_state=rng.integers(2**31)).as_matrix()
        builder.add(name, joint, parent=parent, offset=rng.uniform(-0.5, 0.5, 3),
                    rotation=rotation)
        if isinstance(joint, ik.Hinge | ik.Prismatic):
            leaders.append(name)
        names.append(name)
    return builder.build()
