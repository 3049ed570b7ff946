"""Built-in figures that ship with the package: no files needed to try iksolve.

- ``arm7``: a 7-DOF arm with the kinematic parameters and joint limits of the Franka Emika
  Panda (offsets in metres, published in its documentation), ending in a ``flange`` frame.
- ``humanoid``: a character skeleton of ball joints with limits (``data/humanoid.skel``).
"""

from __future__ import annotations

import numpy as np

from .errors import InputError
from .joints import Hinge
from .model import Model, ModelBuilder

_HALF_PI = np.pi / 2
# (name, offset xyz [m], roll about x [rad], lower, upper, rest) for each Panda joint.
_ARM7 = (
    ("link1", (0.0, 0.0, 0.333), 0.0, -2.8973, 2.8973, 0.0),
    ("link2", (0.0, 0.0, 0.0), -_HALF_PI, -1.7628, 1.7628, -0.785),
    ("link3", (0.0, -0.316, 0.0), _HALF_PI, -2.8973, 2.8973, 0.0),
    ("link4", (0.0825, 0.0, 0.0), _HALF_PI, -3.0718, -0.0698, -2.356),
    ("link5", (-0.0825, 0.384, 0.0), -_HALF_PI, -2.8973, 2.8973, 0.0),
    ("link6", (0.0, 0.0, 0.0), _HALF_PI, -0.0175, 3.7525, 1.571),
    ("link7", (0.088, 0.0, 0.0), _HALF_PI, -2.8973, 2.8973, 0.785),
)


def _roll(angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) about x by `angle` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def arm7() -> Model:
    """The Panda-like 7-DOF arm: ``base`` -> ``link1`` .. ``link7`` -> ``flange`` (+0.107 m z)."""
    builder = ModelBuilder("arm7")
    builder.add("base")
    parent = "base"
    for i, (name, offset, roll, lower, upper, rest) in enumerate(_ARM7, start=1):
        joint = Hinge((0.0, 0.0, 1.0), lower=lower, upper=upper, rest=rest, name=f"joint{i}")
        builder.add(name, joint, parent=parent, offset=offset, rotation=_roll(roll))
        parent = name
    builder.add("flange", parent="link7", offset=(0.0, 0.0, 0.107))
    return builder.build()


def builtin_names() -> tuple[str, ...]:
    """Names accepted by `builtin_model`."""
    return ("arm7", "humanoid")


def builtin_model(name: str) -> Model:
    """A built-in figure by name (see `builtin_names`).

    Raises:
        InputError: unknown name.
    """
    if name == "arm7":
        return arm7()
    if name == "humanoid":
        from .io import builtin_path, load_skel

        return load_skel(builtin_path("humanoid"))
    raise InputError(f"unknown built-in figure {name!r}; choose one of {builtin_names()}")
