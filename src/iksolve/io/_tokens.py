"""Words with line numbers, for the whitespace-separated formats (``.skel``, BVH)."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import NamedTuple

import numpy as np

from ..errors import FormatError, ModelError
from ..model import Node

BRACES = ("{", "}")


class Token(NamedTuple):
    """One word of a file and the 1-based line it is on."""

    text: str
    line: int


def split_lines(text: str) -> list[str]:
    r"""`text` split into lines: at ``\n`` (with any ``\r`` run before it) and at other ``\r``."""
    lines = text.split("\n")
    if "\r" in text:
        lines = [part for line in lines for part in line.rstrip("\r").split("\r")]
    return lines


def words(lines: Iterable[str]) -> Iterator[Token]:
    """The words of `lines` with their line numbers, lazily; braces are words of their own."""
    for number, line in enumerate(lines, 1):
        if "{" in line or "}" in line:
            line = line.replace("{", " { ").replace("}", " } ")
        for word in line.split():
            yield Token(word, number)


class TokenStream:
    """A stream of tokens with one token of look-ahead, for one file."""

    def __init__(self, tokens: Iterator[Token], path: str | None):
        self._iter = tokens
        self._ahead: Token | None = None
        self.path = path
        self.last_line = 1

    def peek(self) -> Token | None:
        """The next token without consuming it, or None at the end of the file."""
        if self._ahead is None:
            self._ahead = next(self._iter, None)
        return self._ahead

    def next(self) -> Token | None:
        """Consume and return the next token, or None at the end of the file."""
        token = self.peek()
        self._ahead = None
        if token is not None:
            self.last_line = token.line
        return token

    def rest_of_line(self, line: int) -> list[Token]:
        """Consume the tokens left on `line` up to (not including) a brace."""
        out = []
        while (token := self.peek()) is not None and token.line == line and \
                token.text not in BRACES:
            out.append(self.next())
        return out

    def error(self, reason: str, line: int | None) -> FormatError:
        """A FormatError at `line` of this file."""
        return FormatError(reason, self.path, line)


def check_writable_frame(node: Node, format_name: str) -> None:
    """ModelError unless `node` has a name these formats can hold and an offset-only origin.

    Names must be non-empty, without whitespace or braces (they are words of the file); the
    origin's rotation must be the identity (the formats store offsets only).
    """
    if not node.name or any(c.isspace() or c in "{}" for c in node.name):
        raise ModelError(f"frame {node.name!r}: a {format_name} name must be non-empty, without "
                         "whitespace or braces")
    if not np.array_equal(node.origin[:3, :3], np.eye(3)):
        raise ModelError(f"frame {node.name!r}: origin rotation is not the identity; "
                         f"{format_name} stores offsets only")
