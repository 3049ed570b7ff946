"""XML model files (URDF, SRDF): strict, safe parsing and errors that point into the file."""

from __future__ import annotations

import difflib
from collections.abc import Iterable

from lxml import etree

from ..errors import FormatError


class Source:
    """The file being read: its name for messages and the errors that point into it."""

    def __init__(self, path: str | None):
        self.path = path

    def error(self, reason: str, at: etree._Element | int | None = None) -> FormatError:
        """A FormatError at an element's line, at a line number, or at no line."""
        line = at.sourceline if isinstance(at, etree._Element) else at
        return FormatError(reason, self.path, line)


def hint(name: str, names: Iterable[str]) -> str:
    """', did you mean ...?' for the closest of `names`, or ''."""
    best = difflib.get_close_matches(name, list(names), n=1)
    return f" (did you mean {best[0]!r}?)" if best else ""


def parse_xml(data: bytes, source: Source, encoding: str | None) -> etree._Element:
    """The root element of the XML document `data`, parsed strictly.

    Internal entities are expanded, external ones refused; nothing is fetched from the
    network; comments and processing instructions are dropped.

    Args:
        data: the document's bytes.
        source: the file, for messages.
        encoding: force this encoding, or None to follow the XML declaration.

    Raises:
        FormatError: the XML is malformed (at the line lxml reports).
    """
    parser = etree.XMLParser(encoding=encoding, resolve_entities="internal", no_network=True,
                             load_dtd=False, remove_comments=True, remove_pis=True)
    try:
        return etree.fromstring(data, parser)
    except etree.XMLSyntaxError as err:
        raise source.error(f"malformed XML: {err.msg}", err.lineno) from err
