"""Reader of the self-collision pairs an SRDF (MoveIt's semantic robot description) disables.

Only ``<disable_collisions link1="A" link2="B" reason="..."/>`` elements of the
``<robot>`` element are read; the reason is not kept. Groups, group states, end effectors,
virtual joints, ``<disable_default_collisions>`` and ``<enable_collisions>`` are skipped.
The file is parsed as strictly and safely as a URDF (`iksolve.io.urdf`).
"""

from __future__ import annotations

import os
from collections.abc import Collection
from pathlib import Path

from ._files import read_bytes
from ._xml import Source, hint, parse_xml

MAX_BYTES = 16 * 2**20
"""Largest file (bytes) the reader accepts."""


def read_srdf(path: str | os.PathLike[str], links: Collection[str]) -> frozenset[tuple[str, str]]:
    """The link pairs a ``.srdf`` file disables, each pair sorted.

    Args:
        path: the file.
        links: the robot's link names, which the pairs must name.

    Raises:
        FormatError: the file is missing, unreadable or malformed XML, its root is not
            ``<robot>``, or a ``<disable_collisions>`` lacks ``link1``/``link2``, names
            a link the URDF does not have, or names one link twice (at its line).
    """
    source = Source(os.fspath(path))
    root = parse_xml(read_bytes(Path(path), MAX_BYTES), source, None)
    if root.tag != "robot":
        raise source.error(f"the root element must be <robot>, got <{root.tag}>", root)
    pairs = set()
    for element in root.findall("disable_collisions"):
        names = []
        for attribute in ("link1", "link2"):
            name = element.get(attribute)
            if not name:
                raise source.error(f"<disable_collisions> needs a {attribute} attribute",
                                   element)
            if name not in links:
                raise source.error(f"<disable_collisions {attribute}={name!r}>: the URDF has no "
                                   f"link {name!r}{hint(name, links)}", element)
            names.append(name)
        if names[0] == names[1]:
            raise source.error(f"<disable_collisions> names link {names[0]!r} twice", element)
        pairs.add((min(names), max(names)))
    return frozenset(pairs)
