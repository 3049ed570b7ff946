"""iksolve: inverse kinematics for character skeletons and robots.

The public contract is re-exported here; see ``DESIGN.md`` of the project.
"""

from .errors import FormatError, IKError, InputError, ModelError
from .joints import (
    Ball,
    Custom,
    Fixed,
    Free,
    Hinge,
    Joint,
    Mimic,
    Prismatic,
    Spherical,
    Translation3,
)
from .model import Model, ModelBuilder, Node

__version__ = "0.1.0"

__all__ = [
    "Ball",
    "Custom",
    "FormatError",
    "Fixed",
    "Free",
    "Hinge",
    "IKError",
    "InputError",
    "Joint",
    "Mimic",
    "Model",
    "ModelBuilder",
    "ModelError",
    "Node",
    "Prismatic",
    "Spherical",
    "Translation3",
]
