"""A URDF link's ``<collision>`` elements, kept as written and made into shapes when asked.

Loading a URDF only records each collision's origin and geometry (`collisions_of`), so a
kinematic load stays fast and never fails on geometry or a missing mesh. `LinkCollisions`
makes the shapes when ``Model.collision_shapes`` is read, checking them then:

* ``<box size>``, ``<cylinder radius length>`` and ``<sphere radius>`` are exactly `Box`,
  `Cylinder` (along the collision frame's z axis, as URDF's) and `Sphere`; sizes must be
  finite and > 0.
* ``<mesh filename [scale]>`` (STL, OBJ, DAE, or any format trimesh reads) is bounded by 1
  to 4 capsules that hold every vertex (`iksolve.io.meshes`), fitted once per mesh file
  content and scale and kept on disk. ``scale`` is 3 numbers (or one for all axes), not 0.
* Each shape is placed by the collision's ``<origin xyz rpy>`` in the link's frame.

Errors name the URDF file, the line, the link and, for meshes, the file.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from lxml import etree

from ..errors import FormatError, InputError
from ..geometry import rpy_to_matrix
from ..shapes import Box, Capsule, Cylinder, DeferredShapes, Shape, Sphere
from .meshes import find_mesh, mesh_capsules

GEOMETRIES = ("box", "cylinder", "sphere", "mesh")
"""The URDF geometry elements."""


@dataclass(frozen=True)
class Collision:
    """One ``<collision>`` as written: its origin's and geometry's attributes, and lines.

    Attributes:
        line: 1-based line of the ``<collision>`` element.
        origin: the ``<origin>`` attributes (``xyz``, ``rpy``) and the element's line.
        geometry: the tags of the ``<geometry>`` element's children with their attributes
            and lines (one child in a valid file); None where ``<geometry>`` is missing.
    """

    line: int
    origin: tuple[tuple[tuple[str, str], ...], int]
    geometry: tuple[tuple[str, tuple[tuple[str, str], ...], int], ...] | None


def collisions_of(link: etree._Element) -> tuple[Collision, ...]:
    """The ``<collision>`` elements of a ``<link>``, in file order, unchecked."""
    out = []
    for element in link.findall("collision"):
        origin = element.find("origin")
        geometry = element.find("geometry")
        out.append(Collision(
            element.sourceline,
            ((), element.sourceline) if origin is None
            else (tuple(origin.attrib.items()), origin.sourceline),
            None if geometry is None else tuple(
                (child.tag, tuple(child.attrib.items()), child.sourceline)
                for child in geometry if isinstance(child.tag, str))))
    return tuple(out)


@dataclass(frozen=True)
class LinkCollisions(DeferredShapes):
    """A link's collisions, made into shapes in the link's frame by `resolve`.

    Attributes:
        link: the link's name.
        urdf: the URDF file as given (for messages), None for text.
        folder: the absolute folder relative mesh paths start from.
        collisions: the link's ``<collision>`` elements.
    """

    link: str
    urdf: str | None
    folder: str
    collisions: tuple[Collision, ...]

    def resolve(self) -> tuple[Shape, ...]:
        """The link's shapes, collision by collision.

        Raises:
            FormatError: a collision without one geometry, an unknown geometry, a bad
                number or size, or a mesh that cannot be found or read.
        """
        shapes: list[Shape] = []
        for collision in self.collisions:
            origin = self._origin(collision)
            if not collision.geometry or len(collision.geometry) != 1:
                got = "no <geometry>" if collision.geometry is None else \
                    f"{len(collision.geometry)} geometry elements"
                raise self._error(f"<collision> needs one <geometry> with one of "
                                  f"{', '.join(GEOMETRIES)}; got {got}", collision.line)
            tag, attributes, line = collision.geometry[0]
            shapes.extend(shape.placed(origin)
                          for shape in self._geometry(tag, dict(attributes), line))
        return tuple(shapes)

    def _error(self, reason: str, line: int) -> FormatError:
        return FormatError(f"link {self.link!r}: {reason}", self.urdf, line)

    def _numbers(self, attributes: dict[str, str], name: str, tag: str, line: int,
                 counts: tuple[int, ...], default: list[float] | None = None,
                 positive: bool = False) -> list[float]:
        """The finite numbers of ``<tag name>`` (how many: one of `counts`).

        Raises:
            FormatError: a missing attribute without a `default`, a word that is not a
                number, a count not in `counts`, a number that is not finite, or (with
                `positive`) one <= 0.
        """
        text = attributes.get(name)
        if text is None:
            if default is None:
                raise self._error(f"<{tag}> needs a {name} attribute", line)
            return default
        try:
            values = [float(word) for word in text.split()]
        except ValueError:
            values = []
        if len(values) not in counts or not all(math.isfinite(v) for v in values):
            wanted = "a finite number" if counts == (1,) else \
                f"{' or '.join(map(str, counts))} finite numbers"
            raise self._error(f"<{tag} {name}={text!r}> must be {wanted}", line)
        if positive and min(values) <= 0.0:
            raise self._error(f"<{tag} {name}={text!r}> must be > 0", line)
        return values

    def _origin(self, collision: Collision) -> np.ndarray:
        """(4, 4) the collision's ``<origin>``: T(xyz) · Rz(yaw) · Ry(pitch) · Rx(roll)."""
        attributes, line = dict(collision.origin[0]), collision.origin[1]
        out = np.eye(4)
        out[:3, :3] = rpy_to_matrix(self._numbers(attributes, "rpy", "origin", line, (3,),
                                                  [0.0, 0.0, 0.0]))
        out[:3, 3] = self._numbers(attributes, "xyz", "origin", line, (3,), [0.0, 0.0, 0.0])
        return out

    def _geometry(self, tag: str, attributes: dict[str, str], line: int) -> tuple[Shape, ...]:
        """The shapes of one geometry element, in the collision's frame."""
        if tag == "box":
            size = self._numbers(attributes, "size", tag, line, (3,), positive=True)
            return (Box(np.eye(4), 0.5 * np.array(size)),)
        if tag == "cylinder":
            radius = self._numbers(attributes, "radius", tag, line, (1,), positive=True)[0]
            length = self._numbers(attributes, "length", tag, line, (1,), positive=True)[0]
            return (Cylinder(np.eye(4), radius, length),)
        if tag == "sphere":
            radius = self._numbers(attributes, "radius", tag, line, (1,), positive=True)[0]
            return (Sphere((0.0, 0.0, 0.0), radius),)
        if tag == "mesh":
            return self._mesh(attributes, line)
        raise self._error(f"unknown geometry <{tag}>; URDF geometries: {', '.join(GEOMETRIES)}",
                          line)

    def _mesh(self, attributes: dict[str, str], line: int) -> tuple[Shape, ...]:
        """The capsules bounding a ``<mesh>``, in the collision's frame."""
        uri = attributes.get("filename")
        if not uri:
            raise self._error("<mesh> needs a filename attribute", line)
        scale = self._numbers(attributes, "scale", "mesh", line, (1, 3), [1.0, 1.0, 1.0])
        if min(abs(s) for s in scale) == 0.0:
            raise self._error(f"<mesh scale={attributes['scale']!r}> must not be 0", line)
        try:
            path, places = find_mesh(uri, Path(self.folder))
        except InputError as err:
            raise self._error(str(err), line) from err
        if path is None:
            looked = ", ".join(os.fspath(place) for place in places[:6])
            more = f" and {len(places) - 6} more" if len(places) > 6 else ""
            raise self._error(f"collision mesh {uri!r} not found (looked at {looked}{more})",
                              line)
        try:
            fits = mesh_capsules(path, scale * 3 if len(scale) == 1 else scale)
        except FormatError as err:
            raise self._error(f"cannot read collision mesh {os.fspath(path)} ({uri!r}): "
                              f"{err.reason}", line) from err
        return tuple(Capsule(fit.p0, fit.p1, fit.radius) for fit in fits)
